#include "smc/plant/robot_description.h"

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <numbers>
#include <set>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/common/strict_yaml.h"

namespace smc::plant {
namespace {

// ---------------------------------------------------------------- URDF

// Captures urdfdom's console messages so that a parse failure can say why.
class CaptureOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN && messages.size() < 8) {
      messages.push_back(text);
    }
  }
  std::vector<std::string> messages;
};

// 1-based line of the first `<tag name="name"`, or 0 (urdfdom keeps no line numbers).
int find_element_line(const std::string& text, const std::string& tag, const std::string& name) {
  for (const char quote : {'"', '\''}) {
    const std::string needle = std::string("name=") + quote + name + quote;
    size_t pos = 0;
    while ((pos = text.find(needle, pos)) != std::string::npos) {
      const size_t open = text.rfind('<', pos);
      if (open != std::string::npos && text.compare(open + 1, tag.size(), tag) == 0) {
        return 1 + static_cast<int>(std::count(text.begin(), text.begin() + open, '\n'));
      }
      pos += needle.size();
    }
  }
  return 0;
}

Eigen::Matrix3d to_rotation(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}
Eigen::Vector3d to_vector(const urdf::Vector3& v) {
  return {v.x, v.y, v.z};
}

// Plausible bounds of a URDF's numbers (docs/robot-files.md): far above any arm a servo of
// this kind moves, far below what makes the simulation meaningless.
constexpr double kMaxLinkMass = 1000.0;     // kg
constexpr double kMaxLinkInertia = 1000.0;  // principal moment [kg·m²]
constexpr double kMaxOffset = 100.0;        // |origin xyz| of a joint or a centre of mass [m]
// |lower|, |upper| [rad]: two turns each way, what a log may hold (identify refuses positions
// beyond ±4π rad, the mark of a log in degrees); a joint that turns further is continuous.
constexpr double kMaxJointPosition = 4.0 * std::numbers::pi;
constexpr double kMaxEffort = 10000.0;  // <limit effort> [N·m]

void check_offset(const urdf::Vector3& v, const std::string& source, int line,
                  const std::string& field) {
  const Eigen::Vector3d p{v.x, v.y, v.z};
  if (!p.allFinite() || !(p.norm() <= kMaxOffset)) {
    throw InputError(source, line, field,
                     fmt::format("xyz = ({:.6g}, {:.6g}, {:.6g}) m, expected within {} m of its "
                                 "frame (a length in mm instead of m?)",
                                 v.x, v.y, v.z, kMaxOffset));
  }
}

// Why an inertia about a body's centre of mass is not a real body's ("" when it is): a negative
// principal moment, the triangle inequality I1 + I2 >= I3 broken, or beyond kMaxLinkInertia.
std::string inertia_error(const Eigen::Matrix3d& inertia) {
  if (!inertia.allFinite()) return "not finite";
  const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
  const double tol = 1e-12 * std::max(1.0, eig.cwiseAbs().maxCoeff());
  if (eig.minCoeff() < -tol) {
    return fmt::format(
        "principal moments ({:.3g}, {:.3g}, {:.3g}) kg·m², expected all >= 0 (a "
        "negative or non-physical inertia)",
        eig[0], eig[1], eig[2]);
  }
  if (eig[0] + eig[1] < eig[2] - tol) {
    return fmt::format(
        "principal moments ({:.3g}, {:.3g}, {:.3g}) kg·m² violate the triangle "
        "inequality I1 + I2 >= I3 of a real body",
        eig[0], eig[1], eig[2]);
  }
  if (eig.maxCoeff() > kMaxLinkInertia) {
    return fmt::format("largest principal moment {:.6g} kg·m², expected <= {} kg·m²",
                       eig.maxCoeff(), kMaxLinkInertia);
  }
  return "";
}

// Mass properties of a URDF link in its own frame, validated.
RigidInertia link_inertia(const urdf::Link& link, const std::string& source, int line) {
  RigidInertia body;
  if (!link.inertial) return body;
  const urdf::Inertial& in = *link.inertial;
  const std::string field = "link '" + link.name + "' inertial";
  if (!std::isfinite(in.mass) || in.mass < 0.0 || in.mass > kMaxLinkMass) {
    throw InputError(
        source, line, field + " mass",
        fmt::format("mass = {:.6g}, expected a finite value 0..{} kg", in.mass, kMaxLinkMass));
  }
  check_offset(in.origin.position, source, line, field + " origin");
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (const std::string e = inertia_error(inertia); !e.empty()) {
    throw InputError(source, line, field + " inertia", e);
  }
  body.mass_kg = in.mass;
  const Eigen::Matrix3d r = to_rotation(in.origin.rotation);
  body.com_m = to_vector(in.origin.position);
  body.inertia_kg_m2 = r * inertia * r.transpose();
  return body;
}

int count_children(const TiXmlElement& e, const char* tag) {
  int n = 0;
  for (const TiXmlElement* c = e.FirstChildElement(tag); c; c = c->NextSiblingElement(tag)) ++n;
  return n;
}

// What urdfdom reads silently wrong or not at all: a second <mass> (or <inertia>, <origin>,
// <limit>, ...) where it takes the first, refused; elements the simulation does not model,
// kept as notes. `padded` is the NUL-padded text urdfdom accepted.
// Runs before urdfdom, so that malformed XML and numbers that are not numbers are reported at
// their line (urdfdom keeps no line numbers: "Error parsing Element.", "joint xml is not
// initialized correctly").
void scan_urdf_elements(const std::string& padded, const std::string& source,
                        std::vector<std::string>& notes) {
  TiXmlDocument doc;
  doc.Parse(padded.c_str());
  if (doc.Error()) {
    throw InputError(source, doc.ErrorRow(), "",
                     fmt::format("malformed XML: {} (column {})", doc.ErrorDesc(), doc.ErrorCol()));
  }
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) return;  // urdfdom says what is missing
  const auto where = [&](const TiXmlElement& e) { return fmt::format("{}:{}", source, e.Row()); };
  const auto name_of = [](const TiXmlElement& e) {
    const char* n = e.Attribute("name");
    return std::string(n ? n : "");
  };
  const auto refuse_twice = [&](const TiXmlElement& e, const std::string& what,
                                std::initializer_list<const char*> tags) {
    for (const char* tag : tags) {
      if (count_children(e, tag) > 1) {
        throw InputError(source, e.FirstChildElement(tag)->NextSiblingElement(tag)->Row(),
                         what + " " + tag,
                         fmt::format("a second <{}>: urdfdom would take the first and ignore "
                                     "this one; keep one",
                                     tag));
      }
    }
  };
  // Every number of a space-separated list attribute is finite ("1 0 nan" is not).
  const auto finite_numbers = [&](const TiXmlElement& e, const char* attribute,
                                  const std::string& what, const char* consequence) {
    const char* text = e.Attribute(attribute);
    if (!text) return;
    const char* at = text;
    bool ok = true;
    int count = 0;
    for (;;) {
      while (*at == ' ' || *at == '\t' || *at == '\n' || *at == '\r') ++at;
      if (*at == '\0') break;
      char* end = nullptr;
      const double v = std::strtod(at, &end);
      if (end == at || !std::isfinite(v)) {
        ok = false;
        break;
      }
      ++count;
      at = end;
    }
    if (!ok || count == 0) {
      throw InputError(source, e.Row(), what,
                       fmt::format("{}=\"{}\" is not a finite number{}", attribute,
                                   std::string(text).substr(0, 40), consequence));
    }
  };
  const auto finite_attribute = [&](const TiXmlElement& e, const char* attribute,
                                    const std::string& what) {
    finite_numbers(e, attribute, what,
                   " (urdfdom would drop the link's whole <inertial> and simulate it without "
                   "mass)");
  };
  for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->ValueStr();
    if (tag == "link") {
      const std::string what = "link '" + name_of(*e) + "'";
      refuse_twice(*e, what, {"inertial"});
      if (const TiXmlElement* in = e->FirstChildElement("inertial")) {
        refuse_twice(*in, what + " inertial", {"mass", "inertia", "origin"});
        // urdfdom drops the whole <inertial> of a link whose mass or inertia does not read as
        // a number ("nan", "heavy"), silently: the link would be simulated without mass.
        if (const TiXmlElement* m = in->FirstChildElement("mass")) {
          finite_attribute(*m, "value", what + " inertial mass");
        }
        if (const TiXmlElement* i = in->FirstChildElement("inertia")) {
          for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
            finite_attribute(*i, a, what + " inertial inertia");
          }
        }
        if (const TiXmlElement* o = in->FirstChildElement("origin")) {
          for (const char* a : {"xyz", "rpy"}) finite_numbers(*o, a, what + " inertial origin", "");
        }
      }
    } else if (tag == "joint") {
      const std::string what = "joint '" + name_of(*e) + "'";
      refuse_twice(*e, what,
                   {"origin", "parent", "child", "axis", "limit", "dynamics", "mimic",
                    "safety_controller", "calibration"});
      if (const TiXmlElement* o = e->FirstChildElement("origin")) {
        for (const char* a : {"xyz", "rpy"}) finite_numbers(*o, a, what + " origin", "");
      }
      if (const TiXmlElement* ax = e->FirstChildElement("axis")) {
        finite_numbers(*ax, "xyz", what + " axis", "");
      }
      if (const TiXmlElement* l = e->FirstChildElement("limit")) {
        for (const char* a : {"lower", "upper", "effort", "velocity"}) {
          finite_numbers(*l, a, what + " limit", "");
        }
      }
      if (const TiXmlElement* d = e->FirstChildElement("dynamics")) {
        double damping = 0.0, friction = 0.0;
        d->QueryDoubleAttribute("damping", &damping);
        d->QueryDoubleAttribute("friction", &friction);
        if (damping != 0.0 || friction != 0.0) {
          notes.push_back(fmt::format(
              "{}: {} <dynamics damping=\"{}\" friction=\"{}\"> ignored: a joint's friction "
              "is its servo's (the robot file's `friction`, or its identification)",
              where(*d), what, damping, friction));
        }
      }
      if (const TiXmlElement* sc = e->FirstChildElement("safety_controller")) {
        notes.push_back(fmt::format(
            "{}: {} <safety_controller> ignored: the limits used are <limit lower upper>",
            where(*sc), what));
      }
      if (const TiXmlElement* cal = e->FirstChildElement("calibration")) {
        notes.push_back(fmt::format(
            "{}: {} <calibration> ignored: a joint's zero is the robot file's `zero_ticks` "
            "(smc calibrate)",
            where(*cal), what));
      }
    } else if (tag == "transmission" || tag == "gazebo") {
      notes.push_back(fmt::format(
          "{}: <{}{}> ignored: every joint is driven by its servo, as the robot file says",
          where(*e), tag, name_of(*e).empty() ? "" : " name=\"" + name_of(*e) + "\""));
    }
  }
}

}  // namespace

ArmModel parse_urdf(const std::string& urdf_text, const std::string& source) {
  std::vector<std::string> notes;
  {
    std::string padded = urdf_text;  // NUL-padded, as below
    padded.append(8, '\0');
    scan_urdf_elements(padded, source, notes);  // may throw: before the handler is installed
  }
  CaptureOutput capture;
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    // TinyXML 2.6.2 (under urdfdom) steps over a UTF-8 character by the length its first byte
    // announces, so a character cut short by the end of the text makes it read past the end
    // (found by fuzz/fuzz_urdf: a heap over-read). It stops at a NUL: NULs after the end keep
    // it inside this copy, and the document it sees is the same.
    std::string padded = urdf_text;
    padded.append(8, '\0');
    urdf = urdf::parseURDF(padded);
  } catch (const std::exception& e) {
    capture.messages.push_back(e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!urdf) {
    std::string why = "malformed URDF";
    for (const auto& m : capture.messages) why += "; " + m;
    throw InputError(source, "", why);
  }
  // urdfdom links each link to its children with shared_ptr and does not refuse joint loops:
  // a loop would leak the whole model. Break those links when leaving, whatever happens.
  struct ChildLinksBreaker {
    const urdf::ModelInterfaceSharedPtr& model;
    ~ChildLinksBreaker() {
      for (auto& entry : model->links_) {
        if (entry.second) entry.second->child_links.clear();
      }
    }
  } breaker{urdf};
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (!root) throw InputError(source, "", "URDF has no root link");

  ArmModel model;
  model.name = urdf->getName();
  model.notes = std::move(notes);
  std::set<const urdf::Link*> visited{root.get()};  // a tree reaches every link once
  // Depth-first walk. A fixed joint folds its child into the nearest moving ancestor (or the
  // base); `frame_*` is the pose of the current URDF link in that ancestor's frame.
  std::function<void(const urdf::Link&, int, const Eigen::Matrix3d&, const Eigen::Vector3d&)> walk =
      [&](const urdf::Link& link, int owner, const Eigen::Matrix3d& frame_r,
          const Eigen::Vector3d& frame_p) {
        for (const urdf::JointSharedPtr& uj : link.child_joints) {
          const urdf::LinkConstSharedPtr child = urdf->getLink(uj->child_link_name);
          const int line = find_element_line(urdf_text, "joint", uj->name);
          if (!child) {
            throw InputError(source, line, "joint '" + uj->name + "' child",
                             "unknown link '" + uj->child_link_name + "'");
          }
          if (!visited.insert(child.get()).second) {
            throw InputError(source, line, "joint '" + uj->name + "' child",
                             "link '" + child->name +
                                 "' is reached twice: the joints form a loop or the link has "
                                 "two parent joints (a URDF must be a tree)");
          }
          check_offset(uj->parent_to_joint_origin_transform.position, source, line,
                       "joint '" + uj->name + "' origin");
          const Eigen::Matrix3d jr =
              frame_r * to_rotation(uj->parent_to_joint_origin_transform.rotation);
          const Eigen::Vector3d jp =
              frame_p + frame_r * to_vector(uj->parent_to_joint_origin_transform.position);
          const int link_line = find_element_line(urdf_text, "link", child->name);
          const RigidInertia body = link_inertia(*child, source, link_line);
          if (uj->type == urdf::Joint::FIXED) {
            if (owner >= 0) {
              model.joints[owner].link = combine(model.joints[owner].link, transform(body, jr, jp));
            }
            walk(*child, owner, jr, jp);
            continue;
          }
          if (uj->type != urdf::Joint::REVOLUTE && uj->type != urdf::Joint::CONTINUOUS) {
            throw InputError(source, line, "joint '" + uj->name + "' type",
                             "only revolute, continuous and fixed joints are supported");
          }
          if (uj->mimic) {
            // Simulated as an independent joint it would move on its own; the coupling is not
            // modelled.
            throw InputError(source, line, "joint '" + uj->name + "' mimic",
                             "mimics joint '" + uj->mimic->joint_name +
                                 "': <mimic> joints are not supported (drive them with their "
                                 "own servo, or make them fixed)");
          }
          if (model.dof() >= kMaxJoints) {
            throw InputError(source, line, "joint '" + uj->name + "'",
                             fmt::format("more than {} moving joints", kMaxJoints));
          }
          ArmJoint j;
          j.name = uj->name;
          j.child_link = child->name;
          j.parent = owner;
          j.origin_rotation = jr;
          j.origin_translation_m = jp;
          const Eigen::Vector3d axis = to_vector(uj->axis);
          if (!axis.allFinite() || axis.norm() < 1e-9) {
            throw InputError(source, line, "joint '" + uj->name + "' axis", "zero or not finite");
          }
          j.axis = axis.normalized();
          if (uj->type == urdf::Joint::REVOLUTE) {
            if (!uj->limits) {
              throw InputError(source, line, "joint '" + uj->name + "' limit",
                               "a revolute joint needs <limit lower upper effort velocity>");
            }
            if (!(uj->limits->lower < uj->limits->upper)) {
              throw InputError(source, line, "joint '" + uj->name + "' limit",
                               fmt::format("lower = {} rad, upper = {} rad, expected lower < upper",
                                           uj->limits->lower, uj->limits->upper));
            }
            if (!(std::abs(uj->limits->lower) <= kMaxJointPosition &&
                  std::abs(uj->limits->upper) <= kMaxJointPosition)) {
              throw InputError(
                  source, line, "joint '" + uj->name + "' limit",
                  fmt::format("lower = {:.6g} rad, upper = {:.6g} rad, expected within ±{:.3f} "
                              "rad (±4π: two turns; a joint that turns further is a continuous "
                              "one)",
                              uj->limits->lower, uj->limits->upper, kMaxJointPosition));
            }
            j.lower_rad = uj->limits->lower;
            j.upper_rad = uj->limits->upper;
          }
          if (uj->limits) {
            if (!(uj->limits->velocity >= 0.0)) {
              throw InputError(
                  source, line, "joint '" + uj->name + "' limit velocity",
                  fmt::format("velocity = {:.6g} rad/s, expected >= 0", uj->limits->velocity));
            }
            const double effort = uj->limits->effort;
            if (effort == 0.0 && uj->type == urdf::Joint::CONTINUOUS) {
              // ROS URDFs often give a continuous joint <limit effort="0" velocity="0"/>,
              // meaning "no limit": read so, and said.
              model.notes.push_back(
                  fmt::format("{}:{}: joint '{}' <limit effort=\"0\"> read as no torque limit (a "
                              "continuous joint; the servo's stall torque bounds it)",
                              source, line, uj->name));
            } else if (!(effort > 0.0 && effort <= kMaxEffort)) {
              throw InputError(source, line, "joint '" + uj->name + "' limit effort",
                               fmt::format("effort = {:.6g} N·m, expected 0 < effort <= {} N·m "
                                           "(the torque the joint may ask of its servo: its "
                                           "stall torque, or less)",
                                           effort, kMaxEffort));
            } else {
              j.effort_limit_nm = effort;
            }
          }
          j.link = body;
          model.joints.push_back(j);
          walk(*child, model.dof() - 1, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
        }
      };
  walk(*root, -1, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  if (model.dof() == 0) throw InputError(source, "", "URDF has no revolute or continuous joint");
  return model;
}

namespace {

// ---------------------------------------------------------------- YAML

struct YamlContext {
  std::string source;
  int line(const YAML::Node& n) const { return n.IsDefined() ? n.Mark().line + 1 : 0; }
};

[[noreturn]] void fail(const YamlContext& c, const YAML::Node& n, const std::string& field,
                       const std::string& why) {
  throw InputError(c.source, c.line(n), field, why);
}

double get_double(const YamlContext& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) fail(c, n, field, "expected a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(c, n, field, fmt::format("'{}' is not a number", n.Scalar()));
  }
  if (!std::isfinite(v)) fail(c, n, field, fmt::format("'{}' is not finite", n.Scalar()));
  return v;
}

int get_int(const YamlContext& c, const YAML::Node& n, const std::string& field) {
  const double v = get_double(c, n, field);
  if (v != std::floor(v)) fail(c, n, field, fmt::format("{} is not a whole number", n.Scalar()));
  if (std::abs(v) > 1e9) {
    fail(c, n, field,
         fmt::format("{} is beyond ±1e9 (every field this file holds is smaller)", n.Scalar()));
  }
  return static_cast<int>(v);
}

Eigen::Vector3d get_vec3(const YamlContext& c, const YAML::Node& n, const std::string& field) {
  if (!n.IsSequence() || n.size() != 3) fail(c, n, field, "expected a list of 3 numbers");
  return {get_double(c, n[0], field + "[0]"), get_double(c, n[1], field + "[1]"),
          get_double(c, n[2], field + "[2]")};
}

void check_keys(const YamlContext& c, const YAML::Node& map, const std::string& where,
                const std::set<std::string>& allowed) {
  if (!map.IsMap()) fail(c, map, where, "expected a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(c, kv.first, where.empty() ? key : where + "." + key,
           "unknown field (expected one of: " + list + ")");
    }
  }
}

void check_range(const YamlContext& c, const YAML::Node& n, const std::string& field, double v,
                 double lo, double hi, bool lo_open, const std::string& unit) {
  const bool ok = (lo_open ? v > lo : v >= lo) && v <= hi;
  if (!ok) {
    const std::string u = unit.empty() ? "" : " " + unit;  // no stray space for a count
    fail(c, n, field,
         fmt::format("{} = {}{}, expected {} {}{}{}", field.substr(field.rfind('.') + 1), v, u,
                     lo_open ? ">" : ">=", lo, u,
                     std::isinf(hi) ? "" : fmt::format(" and <= {}{}", hi, u)));
  }
}

// Plausible upper bounds of a servo's physical parameters (docs/robot-files.md): far above
// any hobby or industrial servo, far below what makes the simulation meaningless.
constexpr double kMaxTorqueConstant = 10.0;                       // N·m/A (X series: 0.3..1.5)
constexpr double kMinResistance = 1e-3, kMaxResistance = 1000.0;  // Ω
constexpr double kMaxArmature = 1.0;                              // kg·m²
constexpr double kMaxFriction = 100.0;                            // N·m, N·m·s/rad
constexpr double kMaxStribeckVelocity = 100.0;                    // rad/s
constexpr double kMaxDivisor = 65536.0;
constexpr double kMaxPayloadMass = 1000.0;  // kg
constexpr double kMaxGravity = 100.0;       // |g| [m/s²]

// Reads the fields present in `n` on top of `servo`. `require_all` demands the physical
// fields (used for servo model definitions; per-joint overrides may give any subset).
void read_servo(const YamlContext& c, const YAML::Node& n, const std::string& where,
                ServoModel& servo, bool require_all) {
  check_keys(
      c, n, where,
      {"model", "torque_constant_nm_per_a", "resistance_ohm", "armature_kg_m2", "friction",
       "supply_voltage_v", "firmware", "ticks_per_turn", "velocity_unit_rad_s", "identification"});
  auto field = [&](const YAML::Node& parent, const std::string& key, const std::string& path,
                   bool required, auto&& set) {
    const YAML::Node v = parent[key];
    if (!v) {
      if (required) fail(c, parent, path + "." + key, "missing required field");
      return;
    }
    set(v, path + "." + key);
  };
  field(n, "model", where, false,
        [&](const YAML::Node& v, const std::string&) { servo.model_name = v.as<std::string>(); });
  field(n, "torque_constant_nm_per_a", where, require_all,
        [&](const YAML::Node& v, const std::string& f) {
          servo.motor.torque_constant_nm_per_a = get_double(c, v, f);
          check_range(c, v, f, servo.motor.torque_constant_nm_per_a, 0, kMaxTorqueConstant, true,
                      "N·m/A");
        });
  field(n, "resistance_ohm", where, require_all, [&](const YAML::Node& v, const std::string& f) {
    servo.motor.resistance_ohm = get_double(c, v, f);
    check_range(c, v, f, servo.motor.resistance_ohm, kMinResistance, kMaxResistance, false, "Ω");
  });
  field(n, "armature_kg_m2", where, require_all, [&](const YAML::Node& v, const std::string& f) {
    servo.motor.armature_kg_m2 = get_double(c, v, f);
    check_range(c, v, f, servo.motor.armature_kg_m2, 0, kMaxArmature, false, "kg·m²");
  });
  field(n, "supply_voltage_v", where, require_all, [&](const YAML::Node& v, const std::string& f) {
    servo.supply_voltage_v = get_double(c, v, f);
    check_range(c, v, f, servo.supply_voltage_v, 0, 60, true, "V");
  });
  field(n, "ticks_per_turn", where, false, [&](const YAML::Node& v, const std::string& f) {
    servo.ticks_per_turn = get_int(c, v, f);
    check_range(c, v, f, servo.ticks_per_turn, 1, 1 << 24, false, "");
  });
  field(n, "velocity_unit_rad_s", where, false, [&](const YAML::Node& v, const std::string& f) {
    servo.velocity_unit_rad_s = get_double(c, v, f);
    check_range(c, v, f, servo.velocity_unit_rad_s, 0, 1.0, true, "rad/s");
  });
  field(n, "friction", where, require_all, [&](const YAML::Node& fr, const std::string& fp) {
    check_keys(c, fr, fp,
               {"coulomb_nm", "static_nm", "stribeck_velocity_rad_s", "viscous_nm_s_per_rad"});
    FrictionParams<>& f = servo.motor.friction;
    field(fr, "coulomb_nm", fp, require_all, [&](const YAML::Node& v, const std::string& p) {
      f.coulomb_nm = get_double(c, v, p);
      check_range(c, v, p, f.coulomb_nm, 0, kMaxFriction, false, "N·m");
    });
    field(fr, "static_nm", fp, require_all, [&](const YAML::Node& v, const std::string& p) {
      f.static_nm = get_double(c, v, p);
      check_range(c, v, p, f.static_nm, 0, kMaxFriction, false, "N·m");
    });
    field(fr, "stribeck_velocity_rad_s", fp, require_all,
          [&](const YAML::Node& v, const std::string& p) {
            f.stribeck_velocity_rad_s = get_double(c, v, p);
            check_range(c, v, p, f.stribeck_velocity_rad_s, 0, kMaxStribeckVelocity, true, "rad/s");
          });
    field(fr, "viscous_nm_s_per_rad", fp, require_all,
          [&](const YAML::Node& v, const std::string& p) {
            f.viscous_nm_s_per_rad = get_double(c, v, p);
            check_range(c, v, p, f.viscous_nm_s_per_rad, 0, kMaxFriction, false, "N·m·s/rad");
          });
    if (f.static_nm < f.coulomb_nm) {
      fail(c, fr, fp + ".static_nm",
           fmt::format("static_nm = {} N·m is below coulomb_nm = {} N·m (expected τ_s >= τ_c)",
                       f.static_nm, f.coulomb_nm));
    }
  });
  field(n, "firmware", where, require_all, [&](const YAML::Node& fw, const std::string& fp) {
    check_keys(c, fw, fp,
               {"p_gain_raw", "i_gain_raw", "d_gain_raw", "p_divisor", "i_divisor", "d_divisor",
                "pwm_limit_raw", "rate_hz"});
    FirmwareParams& f = servo.firmware;
    field(fw, "p_gain_raw", fp, require_all, [&](const YAML::Node& v, const std::string& p) {
      f.p_gain_raw = get_int(c, v, p);
      check_range(c, v, p, f.p_gain_raw, 0, 16383, false, "");
    });
    field(fw, "i_gain_raw", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.i_gain_raw = get_int(c, v, p);
      check_range(c, v, p, f.i_gain_raw, 0, 16383, false, "");
    });
    field(fw, "d_gain_raw", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.d_gain_raw = get_int(c, v, p);
      check_range(c, v, p, f.d_gain_raw, 0, 16383, false, "");
    });
    field(fw, "p_divisor", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.p_divisor = get_double(c, v, p);
      check_range(c, v, p, f.p_divisor, 0, kMaxDivisor, true, "");
    });
    field(fw, "i_divisor", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.i_divisor = get_double(c, v, p);
      check_range(c, v, p, f.i_divisor, 0, kMaxDivisor, true, "");
    });
    field(fw, "d_divisor", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.d_divisor = get_double(c, v, p);
      check_range(c, v, p, f.d_divisor, 0, kMaxDivisor, true, "");
    });
    field(fw, "pwm_limit_raw", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.pwm_limit_raw = get_int(c, v, p);
      check_range(c, v, p, f.pwm_limit_raw, 0, 885, false, "");
    });
    field(fw, "rate_hz", fp, false, [&](const YAML::Node& v, const std::string& p) {
      f.rate_hz = get_double(c, v, p);
      check_range(c, v, p, f.rate_hz, 10, 100000, false, "Hz");
    });
  });
}

// ---------------------------------------------------------------- identification files

// The servo fields an identification file (smc-identification/1, docs/formats.md) sets, and
// its read delay. Read here, not with identify::read_identification_file, because plant sits
// below identify (STYLE: dependencies point one way); IdentifiedRobot.PlantReadsWhatIdentifyWrites
// checks that this reader and identify's writer agree.
struct IdentifiedServo {
  JointIdentification identification;
  std::map<std::string, double> values;  // parameter name → value (at_bound values included)
};

// The servo fields an identification replaces: its parameter names are the robot file's.
const std::vector<std::string>& identified_fields() {
  static const std::vector<std::string> fields{"torque_constant_nm_per_a",
                                               "resistance_ohm",
                                               "armature_kg_m2",
                                               "coulomb_nm",
                                               "static_nm",
                                               "stribeck_velocity_rad_s",
                                               "viscous_nm_s_per_rad"};
  return fields;
}

// Reads the identification file `node` names (relative to `dir`), for the robot field
// `field`. Refuses, naming the robot file, the line of `node` and `field`: a file that cannot
// be read or parsed, another schema, a transfer-function model (no physical parameters), a
// missing k_t or R, and values outside the robot file's ranges (k_t, R and the Stribeck
// velocity > 0; armature, friction and read delay >= 0; static >= Coulomb).
IdentifiedServo read_identification(const YamlContext& c, const YAML::Node& node,
                                    const std::string& field, const std::filesystem::path& dir) {
  if (!node.IsScalar() || node.Scalar().empty())
    fail(c, node, field, "expected the path of an identification file (smc identify's output)");
  std::filesystem::path path(node.Scalar());
  if (path.is_relative()) path = dir / path;
  const std::string shown = path.string();
  auto refuse = [&](const std::string& why) { fail(c, node, field, shown + ": " + why); };
  std::string text;
  try {
    text = read_file(shown);
  } catch (const InputError& e) {
    refuse("cannot read the identification file (" + std::string(e.what()) + ")");
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    refuse(fmt::format("line {}: malformed YAML: {}", e.mark.line + 1, e.msg));
  }
  try {
    check_yaml_keys(root, shown);
  } catch (const InputError& e) {
    refuse(fmt::format("line {}: {}: duplicate key", e.line(), e.field()));
  }
  auto at = [](const YAML::Node& n) {
    return n.IsDefined() ? fmt::format("line {}: ", n.Mark().line + 1) : std::string();
  };
  if (!root.IsMap() || !root["schema"] || !root["schema"].IsScalar() ||
      root["schema"].Scalar() != "smc-identification/1") {
    refuse("not an identification result (expected schema smc-identification/1)");
  }
  const YAML::Node model = root["model"];
  if (!model || !model.IsScalar()) refuse("missing model");
  if (model.Scalar() == "transfer-function") {
    refuse(at(model) +
           "model transfer-function has no physical parameters (k_t, R, armature, friction): "
           "identify with a physical model (coulomb-viscous, stribeck, load-dependent)");
  }
  if (model.Scalar() != "coulomb-viscous" && model.Scalar() != "stribeck" &&
      model.Scalar() != "load-dependent") {
    refuse(at(model) + "unknown model '" + model.Scalar() + "'");
  }
  const YAML::Node params = root["parameters"];
  if (!params || !params.IsMap()) refuse("no parameters mapping");
  IdentifiedServo out;
  out.identification.path = shown;
  out.identification.content_hash = fnv1a64_label(fnv1a64(text));
  std::vector<std::string> names = identified_fields();
  names.push_back("read_delay_s");
  for (const std::string& name : names) {
    const YAML::Node p = params[name];
    if (!p) {
      if (name == "torque_constant_nm_per_a" || name == "resistance_ohm")
        refuse("parameters." + name + ": missing");
      continue;
    }
    const YAML::Node v = p.IsMap() ? p["value"] : YAML::Node();
    double value = 0.0;
    bool ok = v && v.IsScalar();
    if (ok) {
      try {
        value = v.as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok || !std::isfinite(value))
      refuse(at(p) + "parameters." + name + ".value: expected a finite number");
    const bool positive = name == "torque_constant_nm_per_a" || name == "resistance_ohm" ||
                          name == "stribeck_velocity_rad_s";
    if (positive ? !(value > 0.0) : !(value >= 0.0)) {
      refuse(fmt::format("{}parameters.{}.value = {}, expected {} 0 (a non-physical fit)", at(p),
                         name, value, positive ? ">" : ">="));
    }
    // The robot file's own plausible ranges: an identified value is held to what the file
    // could have stated (docs/robot-files.md).
    const std::map<std::string, std::pair<double, double>> kRange = {
        {"torque_constant_nm_per_a", {0.0, kMaxTorqueConstant}},
        {"resistance_ohm", {kMinResistance, kMaxResistance}},
        {"armature_kg_m2", {0.0, kMaxArmature}},
        {"coulomb_nm", {0.0, kMaxFriction}},
        {"static_nm", {0.0, kMaxFriction}},
        {"viscous_nm_s_per_rad", {0.0, kMaxFriction}},
        {"stribeck_velocity_rad_s", {0.0, kMaxStribeckVelocity}},
        {"read_delay_s", {0.0, 1.0}}};
    if (const auto r = kRange.find(name); r != kRange.end()) {
      if (value < r->second.first || value > r->second.second) {
        refuse(fmt::format("{}parameters.{}.value = {}, expected {} .. {} (the robot file's range)",
                           at(p), name, value, r->second.first, r->second.second));
      }
    }
    if (const YAML::Node sd = p.IsMap() ? p["stddev"] : YAML::Node(); sd && sd.IsScalar()) {
      double s = 0.0;
      bool number = true;
      try {
        s = sd.as<double>();
      } catch (const YAML::Exception&) {
        number = false;
      }
      if (!number || s < 0.0) {  // NaN: a deviation the fit could not compute, allowed
        refuse(fmt::format("{}parameters.{}.stddev: '{}', expected a deviation >= 0", at(sd), name,
                           sd.Scalar()));
      }
    }
    if (name == "read_delay_s") {
      out.identification.read_delay_s = value;
    } else {
      out.values[name] = value;
    }
  }
  if (out.values.count("static_nm") && out.values.count("coulomb_nm") &&
      out.values.at("static_nm") < out.values.at("coulomb_nm")) {
    refuse(fmt::format("static_nm = {} N·m is below coulomb_nm = {} N·m (expected τ_s >= τ_c)",
                       out.values.at("static_nm"), out.values.at("coulomb_nm")));
  }
  return out;
}

// Replaces the servo's identified fields (k_t, R, armature, friction) by the identification's.
void apply_identified(const IdentifiedServo& id, ServoModel& servo) {
  MotorParams<double>& m = servo.motor;
  FrictionParams<>& f = m.friction;
  const std::map<std::string, double*> targets{
      {"torque_constant_nm_per_a", &m.torque_constant_nm_per_a},
      {"resistance_ohm", &m.resistance_ohm},
      {"armature_kg_m2", &m.armature_kg_m2},
      {"coulomb_nm", &f.coulomb_nm},
      {"static_nm", &f.static_nm},
      {"stribeck_velocity_rad_s", &f.stribeck_velocity_rad_s},
      {"viscous_nm_s_per_rad", &f.viscous_nm_s_per_rad}};
  for (const auto& [name, value] : id.values) *targets.at(name) = value;
}

RigidInertia read_inertia(const YamlContext& c, const YAML::Node& n, const std::string& where) {
  check_keys(c, n, where, {"link", "mass_kg", "com_m", "inertia_kg_m2"});
  RigidInertia body;
  if (!n["mass_kg"]) fail(c, n, where + ".mass_kg", "missing required field");
  body.mass_kg = get_double(c, n["mass_kg"], where + ".mass_kg");
  check_range(c, n["mass_kg"], where + ".mass_kg", body.mass_kg, 0, kMaxPayloadMass, false, "kg");
  if (n["com_m"]) {
    body.com_m = get_vec3(c, n["com_m"], where + ".com_m");
    if (!(body.com_m.norm() <= kMaxOffset)) {
      fail(c, n["com_m"], where + ".com_m",
           fmt::format("|com| = {:.6g} m, expected within {} m of the link's frame",
                       body.com_m.norm(), kMaxOffset));
    }
  }
  if (n["inertia_kg_m2"]) {
    const YAML::Node in = n["inertia_kg_m2"];
    const std::string f = where + ".inertia_kg_m2";
    check_keys(c, in, f, {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"});
    auto g = [&](const char* k) { return in[k] ? get_double(c, in[k], f + "." + k) : 0.0; };
    body.inertia_kg_m2 << g("ixx"), g("ixy"), g("ixz"), g("ixy"), g("iyy"), g("iyz"), g("ixz"),
        g("iyz"), g("izz");
    if (const std::string e = inertia_error(body.inertia_kg_m2); !e.empty()) fail(c, in, f, e);
  }
  return body;
}

RobotDescription build(
    const std::string& yaml_text, const std::string& yaml_source,
    const std::function<std::pair<std::string, std::string>(const std::string&)>& load_urdf) {
  const YamlContext c{yaml_source};
  const std::filesystem::path dir = std::filesystem::path(yaml_source).parent_path();
  const YAML::Node root = load_yaml_strict(yaml_text, yaml_source);
  if (!root.IsMap()) throw InputError(yaml_source, "", "expected a YAML mapping at the top");
  check_keys(c, root, "",
             {"schema", "name", "urdf", "gravity_m_s2", "home_rad", "payload", "servos", "joints"});
  if (!root["schema"] || root["schema"].as<std::string>() != "smc-robot/1") {
    fail(c, root["schema"] ? root["schema"] : root, "schema",
         "expected 'schema: smc-robot/1' (the robot file format and its version)");
  }
  if (!root["urdf"]) fail(c, root, "urdf", "missing required field (path to the URDF)");
  const YAML::Node urdf_node = root["urdf"];
  if (!urdf_node.IsScalar() || urdf_node.Scalar().empty()) {
    fail(c, urdf_node, "urdf", "expected the path of the URDF file (relative to this file)");
  }
  RobotDescription robot;
  robot.source = yaml_source;
  std::pair<std::string, std::string> loaded;
  try {
    loaded = load_urdf(urdf_node.Scalar());
  } catch (const InputError& e) {
    fail(c, urdf_node, "urdf", e.what());
  }
  const auto& [urdf_text, urdf_source] = loaded;
  robot.arm = parse_urdf(urdf_text, urdf_source);
  robot.content_hash = fnv1a64_label(fnv1a64(urdf_text, fnv1a64(yaml_text)));
  robot.name = root["name"] ? root["name"].as<std::string>() : robot.arm.name;
  robot.arm.name = robot.name;
  if (root["gravity_m_s2"]) {
    robot.arm.gravity_m_s2 = get_vec3(c, root["gravity_m_s2"], "gravity_m_s2");
    if (!(robot.arm.gravity_m_s2.norm() <= kMaxGravity)) {
      fail(c, root["gravity_m_s2"], "gravity_m_s2",
           fmt::format("|g| = {} m/s², expected <= {} m/s²", robot.arm.gravity_m_s2.norm(),
                       kMaxGravity));
    }
  }

  std::map<std::string, ServoModel> library;
  std::map<std::string, JointIdentification> library_identification;
  if (root["servos"]) {
    const YAML::Node s = root["servos"];
    if (!s.IsMap()) fail(c, s, "servos", "expected a mapping of servo model names");
    for (const auto& kv : s) {
      const std::string name = kv.first.as<std::string>();
      ServoModel servo;
      servo.model_name = name;
      read_servo(c, kv.second, "servos." + name, servo, true);
      // The datasheet values stay required (and documented in the file); the identified
      // ones replace them.
      if (const YAML::Node id = kv.second["identification"]) {
        const IdentifiedServo identified =
            read_identification(c, id, "servos." + name + ".identification", dir);
        apply_identified(identified, servo);
        library_identification[name] = identified.identification;
      }
      library[name] = servo;
    }
  }
  const YAML::Node joints = root["joints"];
  if (!joints || !joints.IsMap()) {
    fail(c, joints ? joints : root, "joints", "missing mapping of joint name to servo");
  }
  robot.servos.resize(robot.arm.dof());
  std::vector<bool> seen(robot.arm.dof(), false);
  std::set<int> ids;
  for (const auto& kv : joints) {
    const std::string jname = kv.first.as<std::string>();
    const std::string where = "joints." + jname;
    const int index = robot.arm.joint_index(jname);
    if (index < 0) {
      fail(c, kv.first, where, "unknown joint (not a revolute or continuous joint of the URDF)");
    }
    const YAML::Node jn = kv.second;
    if (!jn.IsMap()) fail(c, jn, where, "expected a mapping with at least 'servo' and 'id'");
    if (!jn["servo"]) fail(c, jn, where + ".servo", "missing required field");
    const std::string sname = jn["servo"].as<std::string>();
    const auto it = library.find(sname);
    if (it == library.end())
      fail(c, jn["servo"], where + ".servo", "unknown servo model '" + sname + "'");
    if (!jn["id"]) fail(c, jn, where + ".id", "missing required field (Dynamixel ID)");
    JointServo js;
    js.joint_name = jname;
    js.bus_id = get_int(c, jn["id"], where + ".id");
    check_range(c, jn["id"], where + ".id", js.bus_id, 0, 252, false, "");
    if (!ids.insert(js.bus_id).second) fail(c, jn["id"], where + ".id", "duplicate Dynamixel ID");
    js.servo = it->second;
    if (const auto lid = library_identification.find(sname); lid != library_identification.end())
      js.identification = lid->second;
    YAML::Node overrides = YAML::Clone(jn);
    overrides.remove("servo");
    overrides.remove("id");
    if (jn["zero_ticks"]) {
      js.zero_ticks = get_int(c, jn["zero_ticks"], where + ".zero_ticks");
      check_range(c, jn["zero_ticks"], where + ".zero_ticks", js.zero_ticks, -kMaxExtendedTicks,
                  kMaxExtendedTicks, false, "ticks");
      overrides.remove("zero_ticks");
    }
    if (jn["direction"]) {
      js.direction = get_int(c, jn["direction"], where + ".direction");
      if (js.direction != 1 && js.direction != -1) {
        fail(c, jn["direction"], where + ".direction",
             "expected 1 or -1 (-1: the servo is mounted mirrored)");
      }
      overrides.remove("direction");
    }
    std::optional<IdentifiedServo> joint_identified;
    if (const YAML::Node id = jn["identification"]) {
      // One entry stating a value and the identification that replaces it is contradictory.
      for (const std::string& f : identified_fields()) {
        const bool given =
            f == "torque_constant_nm_per_a" || f == "resistance_ohm" || f == "armature_kg_m2"
                ? static_cast<bool>(jn[f])
                : jn["friction"] && jn["friction"].IsMap() && jn["friction"][f];
        if (given) {
          fail(c, jn, where + (jn[f] ? "." : ".friction.") + f,
               "given together with " + where +
                   ".identification, which sets it: remove one of the two");
        }
      }
      joint_identified = read_identification(c, id, where + ".identification", dir);
      overrides.remove("identification");
    }
    read_servo(c, overrides, where, js.servo, false);
    if (joint_identified) {
      apply_identified(*joint_identified, js.servo);
      js.identification = joint_identified->identification;
    }
    if (js.servo.motor.friction.static_nm < js.servo.motor.friction.coulomb_nm) {
      fail(c, jn, where + ".friction.static_nm", "static_nm below coulomb_nm after overrides");
    }
    robot.servos[index] = js;
    seen[index] = true;
  }
  for (int i = 0; i < robot.arm.dof(); ++i) {
    if (!seen[i]) fail(c, joints, "joints." + robot.arm.joints[i].name, "joint has no servo");
    robot.arm.joints[i].armature_kg_m2 = robot.servos[i].servo.motor.armature_kg_m2;
  }
  for (int i = 0; i < robot.arm.dof(); ++i) {
    const ArmJoint& j = robot.arm.joints[i];
    const Eigen::Matrix3d inertia = j.effective_inertia_kg_m2();
    if (j.link.mass_kg <= 0.0 && inertia.norm() <= 0.0) {
      fail(c, joints, "joints." + j.name,
           "the link it moves has no mass and no inertia (the dynamics would be singular)");
    }
  }
  robot.home_rad.assign(robot.arm.dof(), 0.0);
  if (root["home_rad"]) {
    const YAML::Node h = root["home_rad"];
    if (!h.IsMap()) fail(c, h, "home_rad", "expected a mapping of joint name to angle [rad]");
    for (const auto& kv : h) {
      const std::string jname = kv.first.as<std::string>();
      const int index = robot.arm.joint_index(jname);
      if (index < 0) fail(c, kv.first, "home_rad." + jname, "unknown joint");
      const double v = get_double(c, kv.second, "home_rad." + jname);
      const ArmJoint& j = robot.arm.joints[index];
      if (v < j.lower_rad || v > j.upper_rad) {
        fail(c, kv.second, "home_rad." + jname,
             fmt::format("{} rad is outside the joint limits [{}, {}] rad", v, j.lower_rad,
                         j.upper_rad));
      }
      robot.home_rad[index] = v;
    }
  }
  if (root["payload"]) {
    const YAML::Node p = root["payload"];
    Payload payload;
    if (!p["link"]) fail(c, p, "payload.link", "missing required field");
    payload.link = p["link"].as<std::string>();
    payload.joint_index = robot.arm.link_index(payload.link);
    if (payload.joint_index < 0) {
      fail(c, p["link"], "payload.link",
           "'" + payload.link +
               "' is not a link moved by a joint (fixed links: name the "
               "moving link they are attached to)");
    }
    payload.inertia = read_inertia(c, p, "payload");
    robot.payload = payload;
  }
  return robot;
}

}  // namespace

std::int64_t JointServo::ticks_of(double q_rad) const {
  return zero_ticks + direction * std::llround(q_rad / servo.rad_per_tick());
}

std::optional<double> RobotDescription::largest_identified_read_delay_s() const {
  std::optional<double> out;
  for (const JointServo& js : servos) {
    if (js.identification) out = std::max(out.value_or(0.0), js.identification->read_delay_s);
  }
  return out;
}

ArmModel RobotDescription::arm_with_payload() const {
  if (!payload) return arm;
  return with_payload(arm, payload->joint_index, payload->inertia);
}

RobotDescription load_robot_text(const std::string& yaml_text, const std::string& yaml_source,
                                 const std::string& urdf_text, const std::string& urdf_source) {
  return with_yaml_errors(yaml_source, [&] {
    return build(yaml_text, yaml_source,
                 [&](const std::string&) { return std::make_pair(urdf_text, urdf_source); });
  });
}

RobotDescription load_robot_file(const std::string& yaml_path) {
  const std::string text = read_file(yaml_path);
  return with_yaml_errors(yaml_path, [&] {
    return build(text, yaml_path, [&](const std::string& rel) {
      namespace fs = std::filesystem;
      fs::path p(rel);
      if (p.is_relative()) p = fs::path(yaml_path).parent_path() / p;
      return std::make_pair(read_file(p.string()), p.string());
    });
  });
}

void RobotOverrides::apply(RobotDescription& robot) const {
  for (JointServo& js : robot.servos) {
    if (p_gain_raw) {
      if (*p_gain_raw < 0 || *p_gain_raw > 16383) {
        throw InputError("--kp", "", fmt::format("{} is outside 0..16383", *p_gain_raw));
      }
      js.servo.firmware.p_gain_raw = *p_gain_raw;
    }
    if (supply_voltage_v) {
      if (!(*supply_voltage_v > 0.0 && *supply_voltage_v <= 60.0)) {
        throw InputError("--vin", "", fmt::format("{} V, expected 0 < V <= 60", *supply_voltage_v));
      }
      js.servo.supply_voltage_v = *supply_voltage_v;
    }
    if (firmware_rate_hz) {
      if (!(*firmware_rate_hz >= 10.0 && *firmware_rate_hz <= 100000.0)) {
        throw InputError("--firmware-rate", "",
                         fmt::format("{} Hz, expected 10 to 100000 Hz", *firmware_rate_hz));
      }
      js.servo.firmware.rate_hz = *firmware_rate_hz;
    }
  }
  if (payload_scale) {
    if (!(*payload_scale >= 0.0 && std::isfinite(*payload_scale))) {
      throw InputError("--payload-scale", "", fmt::format("{}, expected >= 0", *payload_scale));
    }
    if (robot.payload) {
      robot.payload->inertia.mass_kg *= *payload_scale;
      robot.payload->inertia.inertia_kg_m2 *= *payload_scale;
    }
  }
}

}  // namespace smc::plant
