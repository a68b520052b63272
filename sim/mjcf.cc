#include "sim/mjcf.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace hydra::sim {

std::string BoxGeomXml(const BoxGeom& box, const std::string& extra) {
  char text[512];
  std::snprintf(text, sizeof text,
                "<geom name=\"%s\" type=\"box\" size=\"%.9g %.9g %.9g\" pos=\"%.9g %.9g %.9g\" "
                "euler=\"0 0 %.9g\" %s/>\n",
                box.name.c_str(), box.half[0], box.half[1], box.half[2], box.pos[0], box.pos[1],
                box.pos[2], box.yaw, extra.c_str());
  return text;
}

std::array<double, 4> YawQuat(double yaw) {
  return {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
}

ScenePart BoxPart(const BoxGeom& box, const std::array<double, 3>& body_position, double body_yaw) {
  const double c = std::cos(body_yaw), s = std::sin(body_yaw);
  ScenePart part;
  part.name = box.name;
  part.shape.type = ShapeType::kBox;
  for (int i = 0; i < 3; ++i) part.shape.size[i] = 2.0 * box.half[i];
  part.pose.position = {body_position[0] + c * box.pos[0] - s * box.pos[1],
                        body_position[1] + s * box.pos[0] + c * box.pos[1],
                        body_position[2] + box.pos[2]};
  part.pose.quat_xyzw = YawQuat(body_yaw + box.yaw);
  return part;
}

Status LoadModelFromXml(const std::string& xml, mjModel** out) {
  // mjVFS holds 2000 file names of 1000 bytes: on the heap.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "hydra_task.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    return Status(StatusCode::kUnsupported, "MuJoCo: cannot make the in-memory MJCF file");
  const int index = mj_findFileVFS(vfs.get(), file);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* model = mj_loadXML(file, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (model == nullptr)
    return Status(StatusCode::kUnsupported,
                  std::string("MuJoCo: cannot compile the task: ") + error);
  *out = model;
  return Status::Ok();
}

}  // namespace hydra::sim
