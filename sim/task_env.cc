// TaskEnv::Create: the task factory.
#include "sim/task_env.h"

#include "sim/gripper_env.h"

namespace hydra::sim {

namespace {

const struct {
  const char* name;
  TaskSpec (*spec)();
} kTasks[] = {{"transport", TransportSpec}, {"insert", InsertSpec}};

}  // namespace

std::vector<std::string> TaskNames() {
  std::vector<std::string> names;
  for (const auto& t : kTasks) names.push_back(t.name);
  return names;
}

Status TaskEnv::Create(const std::string& task, std::unique_ptr<TaskEnv>* out) {
  for (const auto& t : kTasks)
    if (task == t.name) return GripperEnv::Create(t.spec(), out);
  std::string names;
  for (const auto& t : kTasks) names += std::string(names.empty() ? "" : ", ") + t.name;
  return Status(StatusCode::kInvalidArgument,
                "sim: unknown task '" + task + "' (tasks: " + names + ")");
}

}  // namespace hydra::sim
