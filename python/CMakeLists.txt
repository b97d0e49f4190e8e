# The smc Python module (docs/python.md): pybind11 bindings of the libraries, as the package
# `smc` (smc/__init__.py re-exports the compiled smc._core, smc/_core.pyi types it).
#
# In the build tree the package is build/<preset>/python/smc (PYTHONPATH=build/release/python);
# `cmake --install` puts it where Debian's python3 finds it: <prefix>/lib/python3/dist-packages
# for the prefix /usr, <prefix>/lib/python3.<minor>/dist-packages otherwise (/usr/local:
# on Debian's sys.path). SMC_PYTHON_INSTALL_DIR overrides it.
pybind11_add_module(smc_python MODULE
  src/module.cpp src/bind_robot.cpp src/bind_plant.cpp src/bind_control.cpp
  src/bind_identify.cpp src/bind_tune.cpp src/bind_deploy.cpp)
set_target_properties(smc_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/smc)
target_compile_definitions(smc_python PRIVATE SMC_VERSION="${PROJECT_VERSION}")
target_link_libraries(smc_python PRIVATE smc::deploy smc::dxl smc::tune smc::identify
                                         smc::control smc::plant nlohmann_json::nlohmann_json
                                         fmt::fmt smc_warnings)

# The pure-Python part of the package, next to the module in the build tree.
set(smc_python_files smc/__init__.py smc/_core.pyi smc/py.typed)
foreach(file ${smc_python_files})
  configure_file(${file} ${CMAKE_CURRENT_BINARY_DIR}/${file} COPYONLY)
endforeach()

if(NOT DEFINED SMC_PYTHON_INSTALL_DIR)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(smc_python_default lib/python3/dist-packages)
  else()
    set(smc_python_default lib/python3.${Python_VERSION_MINOR}/dist-packages)
  endif()
  set(SMC_PYTHON_INSTALL_DIR ${smc_python_default} CACHE STRING
      "Where cmake --install puts the smc package (relative to the prefix, or absolute)")
endif()
install(TARGETS smc_python LIBRARY DESTINATION ${SMC_PYTHON_INSTALL_DIR}/smc)
install(FILES ${smc_python_files} DESTINATION ${SMC_PYTHON_INSTALL_DIR}/smc)
