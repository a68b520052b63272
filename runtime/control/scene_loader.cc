// JSON scene file -> Scene (format in include/hydra/scene.h).
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "hydra/scene.h"
#include "util/json.h"
#include "util/regular_file.h"

namespace hydra {
namespace {

using json::Value;

Status Bad(const std::string& path, const std::string& what) {
  return Status(StatusCode::kInvalidArgument, "scene: " + path + ": " + what);
}

Status CheckKeys(const Value& v, const std::string& path, std::initializer_list<const char*> keys) {
  if (!v.is_object())
    return Bad(path, std::string("expected an object, got ") + TypeName(v.type()));
  for (const auto& member : v.members()) {
    bool known = false;
    for (const char* k : keys) known = known || member.first == k;
    if (!known) return Bad(path, "unknown key \"" + member.first + "\"");
  }
  return Status::Ok();
}

const Value* Require(const Value& obj, const char* key, const std::string& path, Status* s) {
  const Value* v = obj.Find(key);
  if (v == nullptr) *s = Bad(path, std::string("missing \"") + key + "\"");
  return v;
}

Status ReadNumber(const Value& v, const std::string& path, double* out) {
  if (!v.is_number()) return Bad(path, std::string("expected a number, got ") + TypeName(v.type()));
  *out = v.as_number();
  return Status::Ok();
}

template <size_t N>
Status ReadArray(const Value& v, const std::string& path, std::array<double, N>* out) {
  if (!v.is_array() || v.items().size() != N) {
    return Bad(path, "expected an array of " + std::to_string(N) + " numbers");
  }
  for (size_t i = 0; i < N; ++i) {
    Status s = ReadNumber(v.items()[i], path + "[" + std::to_string(i) + "]", &(*out)[i]);
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

Status ReadPose(const Value& v, const std::string& path, Pose* out) {
  Status s = CheckKeys(v, path, {"position", "quat_xyzw"});
  const Value* position = s.ok() ? Require(v, "position", path, &s) : nullptr;
  const Value* quat = s.ok() ? Require(v, "quat_xyzw", path, &s) : nullptr;
  if (s.ok()) s = ReadArray(*position, path + ".position", &out->position);
  if (s.ok()) s = ReadArray(*quat, path + ".quat_xyzw", &out->quat_xyzw);
  return s;
}

Status ReadShape(const Value& v, const std::string& name, const std::string& path, Shape* out) {
  auto number = [&](const char* key, double* dst) {
    Status s;
    const Value* f = Require(v, key, path, &s);
    return s.ok() ? ReadNumber(*f, path + "." + key, dst) : s;
  };
  Status s;
  if (name == "box") {
    out->type = ShapeType::kBox;
    s = CheckKeys(v, path, {"name", "shape", "pose", "size"});
    const Value* size = s.ok() ? Require(v, "size", path, &s) : nullptr;
    if (s.ok()) s = ReadArray(*size, path + ".size", &out->size);
  } else if (name == "sphere") {
    out->type = ShapeType::kSphere;
    s = CheckKeys(v, path, {"name", "shape", "pose", "radius"});
    if (s.ok()) s = number("radius", &out->radius);
  } else if (name == "capsule" || name == "cylinder") {
    out->type = name == "capsule" ? ShapeType::kCapsule : ShapeType::kCylinder;
    s = CheckKeys(v, path, {"name", "shape", "pose", "radius", "length"});
    if (s.ok()) s = number("radius", &out->radius);
    if (s.ok()) s = number("length", &out->length);
  } else if (name == "convex") {
    out->type = ShapeType::kConvex;
    s = CheckKeys(v, path, {"name", "shape", "pose", "points"});
    const Value* points = s.ok() ? Require(v, "points", path, &s) : nullptr;
    if (s.ok() && !points->is_array()) s = Bad(path + ".points", "expected an array of points");
    for (size_t i = 0; s.ok() && i < points->items().size(); ++i) {
      std::array<double, 3> p{};
      s = ReadArray(points->items()[i], path + ".points[" + std::to_string(i) + "]", &p);
      out->points.push_back(p);
    }
  } else {
    s = Bad(path + ".shape",
            "unknown shape \"" + name + "\" (box, sphere, capsule, cylinder, convex)");
  }
  return s;
}

Status ReadPart(const Value& v, const std::string& path, ScenePart* out) {
  if (!v.is_object())
    return Bad(path, std::string("expected an object, got ") + TypeName(v.type()));
  Status s;
  const Value* name = Require(v, "name", path, &s);
  const Value* shape = s.ok() ? Require(v, "shape", path, &s) : nullptr;
  if (!s.ok()) return s;
  if (!name->is_string()) return Bad(path + ".name", "expected a string");
  if (!shape->is_string()) return Bad(path + ".shape", "expected a string");
  out->name = name->as_string();
  s = ReadShape(v, shape->as_string(), path, &out->shape);
  if (s.ok() && v.Find("pose") != nullptr)
    s = ReadPose(*v.Find("pose"), path + ".pose", &out->pose);
  return s;
}

Status ReadParts(const Value& v, const std::string& path, std::vector<ScenePart>* out) {
  if (!v.is_array()) return Bad(path, std::string("expected an array, got ") + TypeName(v.type()));
  for (size_t i = 0; i < v.items().size(); ++i) {
    ScenePart part;
    Status s = ReadPart(v.items()[i], path + "[" + std::to_string(i) + "]", &part);
    if (!s.ok()) return s;
    out->push_back(std::move(part));
  }
  return Status::Ok();
}

}  // namespace

Status ParseScene(std::string_view json_text, Scene* out) {
  if (json_text.size() > kMaxSceneFileBytes)
    return Status(StatusCode::kInvalidArgument,
                  "scene: " + std::to_string(json_text.size()) + " bytes of JSON, more than the " +
                      std::to_string(kMaxSceneFileBytes) + " allowed");
  Value root;
  Status s = json::Parse(json_text, &root);
  if (!s.ok()) return Status(StatusCode::kInvalidArgument, "scene: " + s.message());
  s = CheckKeys(root, "scene", {"workspace", "gripper", "obstacles"});
  if (!s.ok()) return s;
  Scene scene;
  const Value* gripper = Require(root, "gripper", "scene", &s);
  const Value* obstacles = s.ok() ? Require(root, "obstacles", "scene", &s) : nullptr;
  if (s.ok()) s = ReadParts(*gripper, "gripper", &scene.gripper);
  if (s.ok()) s = ReadParts(*obstacles, "obstacles", &scene.obstacles);
  if (s.ok() && root.Find("workspace") != nullptr) {
    const Value& ws = *root.Find("workspace");
    s = CheckKeys(ws, "workspace", {"min", "max"});
    const Value* lo = s.ok() ? Require(ws, "min", "workspace", &s) : nullptr;
    const Value* hi = s.ok() ? Require(ws, "max", "workspace", &s) : nullptr;
    Workspace w;
    if (s.ok()) s = ReadArray(*lo, "workspace.min", &w.min);
    if (s.ok()) s = ReadArray(*hi, "workspace.max", &w.max);
    scene.workspace = w;
  }
  if (s.ok()) s = ValidateScene(scene);
  if (s.ok()) *out = std::move(scene);
  return s;
}

Status LoadSceneFile(const std::string& path, Scene* out) {
  std::vector<uint8_t> text;
  Status s = ReadRegularFile(path, kMaxSceneFileBytes, &text);
  if (!s.ok())
    return Status(s.code() == StatusCode::kInvalidArgument ? s.code() : StatusCode::kIoError,
                  "scene: " + s.message());
  s = ParseScene(std::string_view(reinterpret_cast<const char*>(text.data()), text.size()), out);
  if (!s.ok()) return Status(s.code(), path + ": " + s.message());
  return s;
}

}  // namespace hydra
