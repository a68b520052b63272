// TaskEnv::Create: the task factory.
#include "sim/task_env.h"

#include "sim/gripper_env.h"

namespace hydra::sim {

std::vector<std::string> TaskNames() { return {"transport", "insert"}; }

Status TaskEnv::Create(const std::string& task, std::unique_ptr<TaskEnv>* out) {
  if (task == "transport") return GripperEnv::Create(TransportSpec(), out);
  if (task == "insert") return GripperEnv::Create(InsertSpec(), out);
  return Status(StatusCode::kInvalidArgument,
                "sim: unknown task '" + task + "' (tasks: transport, insert)");
}

}  // namespace hydra::sim
