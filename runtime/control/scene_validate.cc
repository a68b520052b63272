// Semantic checks on a Scene, shared by the JSON loader and scenes built in code.
#include <cmath>
#include <set>
#include <string>

#include "control/scene_validate.h"

namespace hydra {
namespace {

Status Bad(const std::string& path, const std::string& what) {
  return Status(StatusCode::kInvalidArgument, "scene: " + path + ": " + what);
}

Status CheckPositive(const std::string& path, double v) {
  if (std::isfinite(v) && v > 0.0) return Status::Ok();
  return Bad(path, "must be finite and > 0, got " + std::to_string(v));
}

// `hull`, when given, receives a convex shape's hull.
Status ValidateShape(const Shape& shape, const std::string& path, bool gripper, ConvexHull* hull) {
  Status s;
  switch (shape.type) {
    case ShapeType::kBox:
      for (int i = 0; s.ok() && i < 3; ++i) {
        s = CheckPositive(path + ".size[" + std::to_string(i) + "]", shape.size[i]);
      }
      return s;
    case ShapeType::kSphere:
      return CheckPositive(path + ".radius", shape.radius);
    case ShapeType::kCapsule:
    case ShapeType::kCylinder:
      s = CheckPositive(path + ".radius", shape.radius);
      return s.ok() ? CheckPositive(path + ".length", shape.length) : s;
    case ShapeType::kConvex: {
      if (gripper) {
        return Bad(path + ".shape",
                   "convex gripper parts are not supported (the safety margin inflates only "
                   "box, sphere, capsule and cylinder exactly)");
      }
      for (const auto& p : shape.points) {
        for (double c : p) {
          if (!std::isfinite(c)) return Bad(path + ".points", "not finite");
        }
      }
      ConvexHull computed;
      s = ComputeConvexHull(shape.points, hull != nullptr ? hull : &computed);
      return s.ok() ? s : Bad(path + ".points", s.message());
    }
  }
  return Bad(path + ".shape", "unknown shape type");
}

// Offset of the first byte that breaks UTF-8 (RFC 3629: no overlong forms,
// surrogates or code points above U+10FFFF), or npos.
size_t InvalidUtf8At(const std::string& s) {
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    unsigned lo = 0x80, hi = 0xBF;  // range of the first continuation byte
    if (c < 0x80) {
      extra = 0;
    } else if (c >= 0xC2 && c <= 0xDF) {
      extra = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      extra = 2;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      extra = 3;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (s.size() - i <= static_cast<size_t>(extra)) return i;
    for (int k = 1; k <= extra; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if (d < (k == 1 ? lo : 0x80) || d > (k == 1 ? hi : 0xBF)) return i;
    }
    i += 1 + extra;
  }
  return std::string::npos;
}

// `hulls`, when given, receives each part's convex hull (empty for other shapes).
Status ValidateParts(const std::vector<ScenePart>& parts, const std::string& list, bool gripper,
                     size_t max_parts, std::vector<ConvexHull>* hulls) {
  if (parts.size() > max_parts)
    return Bad(list, std::to_string(parts.size()) + " parts, more than the " +
                         std::to_string(max_parts) + " allowed");
  std::set<std::string> names;
  if (hulls != nullptr) hulls->assign(parts.size(), ConvexHull());
  for (size_t i = 0; i < parts.size(); ++i) {
    const ScenePart& part = parts[i];
    const std::string path = list + "[" + std::to_string(i) + "]";
    if (part.name.empty()) return Bad(path + ".name", "must not be empty");
    const size_t bad = InvalidUtf8At(part.name);
    if (bad != std::string::npos)
      return Bad(path + ".name", "is not valid UTF-8 (byte " + std::to_string(bad) + ")");
    if (!names.insert(part.name).second) {
      return Bad(path + ".name", "duplicate name \"" + part.name + "\" in " + list);
    }
    Status s = ValidateShape(part.shape, path, gripper, hulls != nullptr ? &(*hulls)[i] : nullptr);
    if (!s.ok()) return s;
    s = ValidatePose(part.pose, (path + ".pose").c_str());
    if (!s.ok()) return Status(s.code(), "scene: " + s.message());
  }
  return Status::Ok();
}

}  // namespace

const char* ShapeTypeName(ShapeType type) {
  switch (type) {
    case ShapeType::kBox:
      return "box";
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kCapsule:
      return "capsule";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kConvex:
      return "convex";
  }
  return "unknown";
}

Status ValidateScene(const Scene& scene) { return ValidateScene(scene, nullptr); }

Status ValidateScene(const Scene& scene, std::vector<ConvexHull>* obstacle_hulls) {
  if (scene.gripper.empty()) return Bad("gripper", "needs at least one part");
  Status s = ValidateParts(scene.gripper, "gripper", true, kMaxGripperParts, nullptr);
  if (s.ok()) s = ValidateParts(scene.obstacles, "obstacles", false, kMaxObstacles, obstacle_hulls);
  if (!s.ok() || !scene.workspace) return s;
  for (int i = 0; i < 3; ++i) {
    const double lo = scene.workspace->min[i], hi = scene.workspace->max[i];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      return Bad("workspace", "need finite min < max on axis " + std::to_string(i) + ", got " +
                                  std::to_string(lo) + " and " + std::to_string(hi));
    }
  }
  return Status::Ok();
}

}  // namespace hydra
