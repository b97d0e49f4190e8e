# Presets: the robot files in robots/ are compiled into the library so `--robot cool3` works
# from any directory; edits to them re-run the configure step.
set(SMC_PRESETS pendulum1 planar2 cool3 arm6)
set(_preset_cpp "${CMAKE_CURRENT_BINARY_DIR}/preset_data.cpp")
set(_body "// Generated from plant/robots by plant/CMakeLists.txt. Do not edit.\n")
string(APPEND _body "#include \"preset_data.h\"\nnamespace smc::plant::detail {\n")
string(APPEND _body "const std::vector<PresetText>& preset_texts() {\n")
string(APPEND _body "  static const std::vector<PresetText> presets = {\n")
foreach(p ${SMC_PRESETS})
  foreach(ext yaml urdf)
    set(_f "${CMAKE_CURRENT_SOURCE_DIR}/robots/${p}.${ext}")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_f}")
    file(READ "${_f}" _text_${ext})
  endforeach()
  string(APPEND _body "    {\"${p}\", R\"smc_preset(${_text_yaml})smc_preset\",\n")
  string(APPEND _body "     R\"smc_preset(${_text_urdf})smc_preset\", \"${p}.urdf\"},\n")
endforeach()
string(APPEND _body "  };\n  return presets;\n}\n}  // namespace smc::plant::detail\n")
file(CONFIGURE OUTPUT "${_preset_cpp}" CONTENT "${_body}" @ONLY)

smc_add_library(plant
  SOURCES src/arm_model.cpp src/dynamics.cpp src/robot_description.cpp src/presets.cpp
          src/plant.cpp src/bullet_multibody.cpp src/trajectory.cpp src/excitation.cpp src/recorder.cpp src/log.cpp "${_preset_cpp}"
  PUBLIC_DEPS smc::common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::BULLET64 yaml-cpp urdfdom::urdfdom_model PkgConfig::TINYXML fmt::fmt)
target_include_directories(smc_plant PRIVATE src)
