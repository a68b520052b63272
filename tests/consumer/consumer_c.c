/* consumer_c MODEL: the installed C API from a C program. Loads a policy,
 * sets every input by name (synthetic values of the listed shapes), steps
 * twice. Exit 0 when the outputs are finite, 1 otherwise. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hydra/c_api.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: consumer_c MODEL\n");
    return 2;
  }
  hydra_policy* policy = NULL;
  if (hydra_policy_load(argv[1], NULL, &policy) != HYDRA_OK) {
    fprintf(stderr, "consumer_c: %s\n", hydra_last_error());
    return 1;
  }
  const int n = hydra_policy_input_count(policy);
  void* buffers[16] = {0};
  int ok = n <= 16;
  for (int i = 0; ok && i < n; ++i) {
    hydra_input_info info;
    ok = hydra_policy_input(policy, i, &info) == HYDRA_OK;
    if (ok && info.kind == HYDRA_INPUT_IMAGE) {
      const size_t bytes = (size_t)info.shape[0] * info.shape[1] * info.shape[2];
      uint8_t* frame = malloc(bytes);
      for (size_t j = 0; frame && j < bytes; ++j) frame[j] = (uint8_t)(j * 7 % 251);
      buffers[i] = frame;
      ok = frame && hydra_policy_set_image(policy, info.name, frame, info.shape[0], info.shape[1],
                                           0) == HYDRA_OK;
    } else if (ok) {
      float* v = malloc(sizeof(float) * info.shape[0]);
      for (int j = 0; v && j < info.shape[0]; ++j) v[j] = 0.1f;
      buffers[i] = v;
      ok = v && hydra_policy_set_low_dim(policy, info.name, v, info.shape[0]) == HYDRA_OK;
    }
  }
  hydra_policy_output out;
  for (int t = 0; ok && t < 2; ++t) ok = hydra_policy_step(policy, &out) == HYDRA_OK;
  for (int i = 0; ok && i < out.action_dim; ++i) ok = isfinite(out.action[i]);
  if (ok)
    printf("consumer_c: %d inputs, action[0] %.6f\n", n, out.action[0]);
  else
    fprintf(stderr, "consumer_c: failed: %s\n", hydra_last_error());
  for (int i = 0; i < 16; ++i) free(buffers[i]);
  hydra_policy_free(policy);
  return ok ? 0 : 1;
}
