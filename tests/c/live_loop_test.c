/* The live loop from C, with a scripted clock: committed ticks equal the
 * policy + mode machine stepped by hand, bit for bit; each hold reason the C
 * API can reach from its inputs and clock (stale, skewed, deadline missed,
 * invalid input; unsafe needs a damaged blob: tests/cpp/live_loop_test.cc);
 * a missed deadline undone; counters; options' struct_size.
 *
 * usage: live_loop_test FIXTURE_DIR */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "hydra/c_api.h"

/* Reads return `now`, then add `per_read`. */
typedef struct script_clock {
  double now, per_read;
} script_clock;

static double read_clock(void* user) {
  script_clock* c = (script_clock*)user;
  const double t = c->now;
  c->now += c->per_read;
  return t;
}

/* small_two_camera's inputs for tick `seed`: two 48x64 frames, pose, gripper. */
typedef struct inputs {
  uint8_t image[48 * 64 * 3], ego[48 * 64 * 3];
  float position[3], quat[4], gripper;
} inputs;

static void make_inputs(int seed, inputs* in) {
  uint32_t x = 2654435761u * (uint32_t)(seed + 1);
  for (size_t i = 0; i < sizeof(in->image); ++i) {
    in->image[i] = (uint8_t)((x = x * 1664525u + 1013904223u) >> 24);
    in->ego[i] = (uint8_t)((x = x * 1664525u + 1013904223u) >> 24);
  }
  const float position[3] = {0.1f + 0.01f * (float)seed, -0.2f, 0.3f};
  const float quat[4] = {0.f, 0.f, 0.f, 1.f};
  memcpy(in->position, position, sizeof(position));
  memcpy(in->quat, quat, sizeof(quat));
  in->gripper = 0.02f;
}

static void set_all(hydra_live_loop* loop, const inputs* in, double stamp) {
  CHECK_OK(hydra_live_loop_set_image(loop, "image", in->image, 48, 64, 0, NULL, stamp));
  CHECK_OK(hydra_live_loop_set_image(loop, "ego_image", in->ego, 48, 64, 0, NULL, stamp));
  CHECK_OK(hydra_live_loop_set_low_dim(loop, "ee_position", in->position, 3, stamp));
  CHECK_OK(hydra_live_loop_set_low_dim(loop, "ee_orientation", in->quat, 4, stamp));
  CHECK_OK(hydra_live_loop_set_low_dim(loop, "gripper_pos", &in->gripper, 1, stamp));
}

/* The same tick by hand: policy step, then the mode machine at control time
 * `time_s`. */
static hydra_tick_result by_hand(hydra_policy* policy, hydra_mode_machine* machine,
                                 const inputs* in, double time_s) {
  hydra_policy_output out;
  hydra_tick_result r;
  memset(&r, 0, sizeof(r));
  CHECK_OK(hydra_policy_set_image(policy, "image", in->image, 48, 64, 0));
  CHECK_OK(hydra_policy_set_image(policy, "ego_image", in->ego, 48, 64, 0));
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_position", in->position, 3));
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_orientation", in->quat, 4));
  CHECK_OK(hydra_policy_set_low_dim(policy, "gripper_pos", &in->gripper, 1));
  CHECK_OK(hydra_policy_step(policy, &out));
  hydra_pose pose = {{in->position[0], in->position[1], in->position[2]},
                     {in->quat[0], in->quat[1], in->quat[2], in->quat[3]}};
  CHECK_OK(hydra_mode_machine_tick(machine, &out, &pose, time_s, &r));
  return r;
}

static int same_command(const hydra_command* a, const hydra_command* b) {
  if (a->source != b->source || a->action_dim != b->action_dim) return 0;
  for (int i = 0; i < a->action_dim; ++i)
    if (a->action[i] != b->action[i]) return 0;
  return 1;
}

static char* join(const char* dir, const char* name) {
  char* path = malloc(strlen(dir) + strlen(name) + 2);
  sprintf(path, "%s/%s", dir, name);
  return path;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s FIXTURE_DIR\n", argv[0]);
    return 2;
  }
  char* blob = join(argv[1], "small_two_camera.hblob");
  script_clock clock = {100.0, 0.0};
  hydra_live_loop_options options;
  hydra_live_loop_options_init(&options);
  CHECK(options.struct_size == sizeof(options) && options.tick_seconds == 0.1);
  CHECK(options.max_age_s == 0.15 && options.max_skew_s == 0.1 && options.deadline_s == 0.08);
  options.clock = read_clock;
  options.clock_user = &clock;
  hydra_live_loop* loop = NULL;
  CHECK_OK(hydra_live_loop_create(blob, &options, &loop));
  hydra_policy* policy = NULL;
  hydra_mode_machine* machine = NULL;
  hydra_mode_machine_config config;
  hydra_mode_machine_config_init(&config);
  CHECK_OK(hydra_policy_load(blob, NULL, &policy));
  CHECK_OK(hydra_mode_machine_create(&config, NULL, &machine));
  if (loop == NULL || policy == NULL || machine == NULL) return 1;
  CHECK(hydra_policy_input_count(hydra_live_loop_policy(loop)) == 5);

  hydra_live_tick t;
  inputs in;
  /* Nothing received yet. */
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_STALE && t.tick == -1);
  CHECK(strcmp(t.detail, "input 'image': nothing received yet") == 0);
  CHECK(t.result.command.source == HYDRA_COMMAND_HOLD && t.result.command.action_dim == 7);

  /* Fresh inputs: the by-hand commands, bit for bit; control time 0.1 s per tick. */
  double control_time = 0.0;
  for (int k = 0; k < 3; ++k) {
    make_inputs(k, &in);
    set_all(loop, &in, clock.now);
    CHECK_OK(hydra_live_loop_tick(loop, &t));
    CHECK(t.hold == HYDRA_HOLD_NONE && t.tick == k && strcmp(t.detail, "") == 0);
    const hydra_tick_result r = by_hand(policy, machine, &in, control_time);
    control_time += 0.1;
    CHECK(same_command(&t.result.command, &r.command));
    clock.now += 0.1;
  }

  /* Old, skewed, over the deadline (then undone), refused. */
  make_inputs(3, &in);
  set_all(loop, &in, clock.now - 0.2);
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_STALE && strstr(t.detail, "is 0.2 s old (max_age_s 0.15 s)") != NULL);
  set_all(loop, &in, clock.now);
  CHECK_OK(hydra_live_loop_set_low_dim(loop, "gripper_pos", &in.gripper, 1, clock.now - 0.12));
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_SKEWED &&
        strstr(t.detail, "inputs 'gripper_pos' and 'image' are 0.12 s apart") != NULL);
  set_all(loop, &in, clock.now);
  clock.per_read = 0.09;
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  clock.per_read = 0.0;
  CHECK(t.hold == HYDRA_HOLD_DEADLINE_MISSED && strstr(t.detail, "deadline_s 0.08 s") != NULL);
  CHECK(t.result.command.source == HYDRA_COMMAND_HOLD && t.result.command.action[0] == 0.0);
  CHECK(hydra_policy_tick(hydra_live_loop_policy(loop)) == 3);
  clock.now += 0.1;
  set_all(loop, &in, clock.now);
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_NONE && t.tick == 3);
  hydra_tick_result r = by_hand(policy, machine, &in, control_time);
  CHECK(same_command(&t.result.command, &r.command));

  /* A frame in another encoding: the same scene as bgra8 commits; yuv is refused. */
  static uint8_t bgra[48 * 64 * 4];
  for (int p = 0; p < 48 * 64; ++p) {
    for (int k = 0; k < 3; ++k) bgra[4 * p + k] = in.image[3 * p + 2 - k]; /* image is rgb */
    bgra[4 * p + 3] = 255;
  }
  clock.now += 0.1;
  set_all(loop, &in, clock.now);
  CHECK_OK(hydra_live_loop_set_image(loop, "image", bgra, 48, 64, 0, "bgra8", clock.now));
  CHECK_FAILS(hydra_live_loop_set_image(loop, "image", bgra, 48, 64, 0, "yuv", clock.now),
              HYDRA_INVALID_ARGUMENT, "unknown pixel encoding 'yuv'");
  CHECK_OK(hydra_live_loop_set_image(loop, "image", bgra, 48, 64, 0, "bgra8", clock.now));
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_NONE && t.tick == 4);
  control_time += 0.1;
  r = by_hand(policy, machine, &in, control_time);
  CHECK(same_command(&t.result.command, &r.command));

  const float two[2] = {0.f, 0.f};
  CHECK_FAILS(hydra_live_loop_set_low_dim(loop, "gripper_pos", two, 2, clock.now),
              HYDRA_INVALID_ARGUMENT, "input 'gripper_pos': got 2 values, the policy expects 1");
  CHECK_OK(hydra_live_loop_tick(loop, &t));
  CHECK(t.hold == HYDRA_HOLD_INVALID_INPUT && strstr(t.detail, "gripper_pos") != NULL);
  CHECK_FAILS(hydra_live_loop_set_low_dim(loop, "nope", two, 1, clock.now), HYDRA_NOT_FOUND,
              "no low-dim input 'nope'; the policy reads: image, ego_image, ee_position");

  hydra_live_counters counters;
  hydra_live_loop_get_counters(loop, &counters);
  CHECK(counters.ticks == 10 && counters.by_reason[HYDRA_HOLD_NONE] == 5);
  CHECK(counters.by_reason[HYDRA_HOLD_STALE] == 2 && counters.by_reason[HYDRA_HOLD_SKEWED] == 1);
  CHECK(counters.by_reason[HYDRA_HOLD_DEADLINE_MISSED] == 1);
  CHECK(counters.by_reason[HYDRA_HOLD_INVALID_INPUT] == 1);
  CHECK(strcmp(hydra_hold_reason_name(HYDRA_HOLD_DEADLINE_MISSED), "deadline_missed") == 0);
  hydra_live_loop_reset(loop);
  hydra_live_loop_get_counters(loop, &counters);
  CHECK(counters.ticks == 0 && hydra_policy_tick(hydra_live_loop_policy(loop)) == 0);
  hydra_live_loop_free(loop);

  /* struct_size: a caller's struct this library does not know is refused. */
  options.struct_size = sizeof(options) + 8;
  loop = NULL;
  CHECK_FAILS(hydra_live_loop_create(blob, &options, &loop), HYDRA_INVALID_ARGUMENT,
              "options struct_size");
  CHECK(loop == NULL);
  hydra_live_loop_options_init(&options);
  options.deadline_s = -1.0;
  CHECK_FAILS(hydra_live_loop_create(blob, &options, &loop), HYDRA_INVALID_ARGUMENT,
              "deadline_s must be finite and > 0");

  hydra_mode_machine_free(machine);
  hydra_policy_free(policy);
  free(blob);
  if (failures > 0) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("live_loop_test: all checks passed\n");
  return 0;
}
