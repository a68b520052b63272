#include "hydra/log.h"

#include <string>

namespace hydra {
namespace {

LogCallback callback = nullptr;
void* callback_user = nullptr;

}  // namespace

void SetLogCallback(LogCallback cb, void* user) {
  callback = cb;
  callback_user = user;
}

void LogMessage(LogLevel level, std::string_view message) {
  if (callback == nullptr) return;
  const std::string line(message);
  callback(level, line.c_str(), callback_user);
}

}  // namespace hydra
