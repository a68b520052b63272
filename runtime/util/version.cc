#include "hydra/version.h"

namespace hydra {

const char* Version() { return HYDRA_VERSION_STRING; }

}  // namespace hydra
