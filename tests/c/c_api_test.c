/* The C API from C: scene + segment checker, mode machine and error paths.
 *
 * usage: c_api_test SCENE.json */
#include "hydra/c_api.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

/* A call that must succeed; on failure prints the last error. */
#define CHECK_OK(call)                                                    \
  do {                                                                    \
    hydra_status check_ok_status_ = (call);                               \
    if (check_ok_status_ != HYDRA_OK) {                                   \
      fprintf(stderr, "%s:%d: %s -> %s: %s\n", __FILE__, __LINE__, #call, \
              hydra_status_name(check_ok_status_), hydra_last_error());   \
      ++failures;                                                         \
    }                                                                     \
  } while (0)

/* A call that must fail with `code` and an error message containing `text`. */
#define CHECK_FAILS(call, code, text)                                                          \
  do {                                                                                         \
    hydra_status check_fails_status_ = (call);                                                 \
    if (check_fails_status_ != (code) || strstr(hydra_last_error(), (text)) == NULL) {         \
      fprintf(stderr, "%s:%d: %s -> %s \"%s\", expected %s with \"%s\"\n", __FILE__, __LINE__, \
              #call, hydra_status_name(check_fails_status_), hydra_last_error(),               \
              hydra_status_name(code), (text));                                                \
      ++failures;                                                                              \
    }                                                                                          \
  } while (0)

static hydra_pose at(double x, double y, double z) {
  hydra_pose p = {{x, y, z}, {0, 0, 0, 1}};
  return p;
}

/* A 7-d policy output: mode logits +-2, no motion, gripper 0.5, a waypoint. */
static hydra_policy_output output(int mode, hydra_pose waypoint) {
  hydra_policy_output o;
  memset(&o, 0, sizeof(o));
  o.has_mode = true;
  o.mode_logits[0] = mode == 0 ? 2.f : -2.f;
  o.mode_logits[1] = -o.mode_logits[0];
  o.mode = mode;
  o.action_dim = 7;
  o.action[6] = 0.5f;
  o.has_waypoint = true;
  for (int i = 0; i < 3; ++i) o.waypoint_position[i] = (float)waypoint.position[i];
  for (int i = 0; i < 4; ++i) o.waypoint_quat_xyzw[i] = (float)waypoint.quat_xyzw[i];
  return o;
}

/* One 10 Hz tick at *time_s; the arm then executes the command's translation
 * exactly (these tests keep the orientation fixed). */
static hydra_tick_result tick(hydra_mode_machine* machine, const hydra_policy_output* o,
                              hydra_pose* pose, double* time_s) {
  hydra_tick_result r;
  CHECK_OK(hydra_mode_machine_tick(machine, o, pose, *time_s, &r));
  if (r.command.source != HYDRA_COMMAND_HOLD) {
    for (int i = 0; i < 3; ++i) pose->position[i] += r.command.action[i];
  }
  *time_s += 0.1;
  return r;
}

static void test_scene_and_checker(const char* scene_path, hydra_segment_checker** checker) {
  hydra_scene* scene = NULL;
  CHECK_OK(hydra_scene_load(scene_path, &scene));
  CHECK_OK(hydra_segment_checker_create(scene, 0.0, checker));
  hydra_scene_free(scene); /* the checker keeps what it needs */
  if (*checker == NULL) return;

  hydra_pose from = at(0, 0, 0.3), through_wall = at(0.9, 0, 0.3), beside = at(0.3, 0.2, 0.3);
  hydra_segment_check c;
  CHECK_OK(hydra_segment_checker_check(*checker, &from, &through_wall, &c));
  CHECK(c.verdict == HYDRA_SEGMENT_COLLISION && !c.safe);
  CHECK(c.obstacle != NULL && strcmp(c.obstacle, "wall") == 0);
  /* The cube's face (half side 1 cm) meets the wall's (x = 0.495) at x = 0.485. */
  CHECK(fabs(c.time_of_contact - 0.485 / 0.9) < 1e-3);
  CHECK(strcmp(hydra_segment_verdict_name(c.verdict), "collision") == 0);

  CHECK_OK(hydra_segment_checker_check(*checker, &from, &beside, &c));
  CHECK(c.verdict == HYDRA_SEGMENT_FREE && c.safe && c.obstacle == NULL);
  CHECK(c.time_of_contact == 1.0);
  CHECK(hydra_last_error()[0] == '\0');

  hydra_pose up = at(0, 0, 0.9);
  CHECK_OK(hydra_segment_checker_check(*checker, &from, &up, &c));
  CHECK(c.verdict == HYDRA_SEGMENT_OUTSIDE_WORKSPACE && c.obstacle == NULL);

  hydra_pose bad = at(0, 0, NAN);
  CHECK_FAILS(hydra_segment_checker_check(*checker, &from, &bad, &c), HYDRA_INVALID_ARGUMENT,
              "position is not finite");
}

static void test_mode_machine(const hydra_segment_checker* checker) {
  hydra_mode_machine_config config;
  hydra_mode_machine_config_init(&config);
  CHECK(config.timeout_s == 5.0 && config.controller.max_pos_step == 0.025);
  hydra_mode_machine* machine = NULL;
  CHECK_OK(hydra_mode_machine_create(&config, checker, &machine));
  if (machine == NULL) return;

  hydra_pose pose = at(0, 0, 0.3);
  double t = 0.0;
  hydra_policy_output dense = output(1, at(1, 1, 1));
  dense.action[0] = 0.01f;
  hydra_tick_result r = tick(machine, &dense, &pose, &t);
  CHECK(r.command.source == HYDRA_COMMAND_DENSE && r.event.mode == 1 && !r.event.latched);
  CHECK(r.command.action_dim == 7 && r.command.action[0] == 0.01f);
  CHECK(r.event.segment_ticks == 0 && r.event.rejection == HYDRA_REJECT_NONE);

  /* Sparse: latch, follow at 2.5 cm per tick ignoring the policy, release
   * when reached. The dense tick moved the arm to x = 0.01. */
  const hydra_pose target = at(0.07, 0, 0.3);
  hydra_policy_output sparse = output(0, target);
  r = tick(machine, &sparse, &pose, &t);
  CHECK(r.command.source == HYDRA_COMMAND_WAYPOINT && r.event.latched && r.event.latched_now);
  CHECK(fabs(r.command.action[0] - 0.025) < 1e-9 && r.command.action[6] == 0.5f);
  CHECK(r.event.segment_ticks == 1 && r.event.segment_seconds == 0.0);
  CHECK(fabs(r.event.waypoint.position[0] - 0.07) < 1e-7);
  CHECK(hydra_mode_machine_latched(machine));
  r = tick(machine, &dense, &pose, &t);
  CHECK(r.command.source == HYDRA_COMMAND_WAYPOINT && r.event.latched && !r.event.latched_now);
  CHECK(r.event.mode == 1 && r.event.segment_ticks == 2);
  CHECK(fabs(r.event.segment_seconds - 0.1) < 1e-12);
  r = tick(machine, &sparse, &pose, &t);
  CHECK(r.command.source == HYDRA_COMMAND_WAYPOINT && fabs(r.command.action[0] - 0.01) < 1e-7);
  r = tick(machine, &dense, &pose, &t);
  CHECK(r.event.release == HYDRA_RELEASE_REACHED && !r.event.latched);
  CHECK(r.command.source == HYDRA_COMMAND_DENSE && r.command.action[0] == 0.01f);
  CHECK(r.event.segment_ticks == 4);
  CHECK(strcmp(hydra_release_reason_name(r.event.release), "reached") == 0);

  /* A waypoint behind the wall is rejected, naming the wall; the dense action runs. */
  hydra_policy_output behind_wall = output(0, at(0.9, 0, 0.3));
  r = tick(machine, &behind_wall, &pose, &t);
  CHECK(r.event.rejection == HYDRA_REJECT_COLLISION && !r.event.latched);
  CHECK(r.command.source == HYDRA_COMMAND_DENSE);
  CHECK(r.event.check.obstacle != NULL && strcmp(r.event.check.obstacle, "wall") == 0);
  CHECK(r.event.check.time_of_contact > 0.0 && r.event.check.time_of_contact < 1.0);
  CHECK(strcmp(hydra_latch_rejection_name(r.event.rejection), "collision") == 0);

  /* A non-finite pose while latched: error, release, hold, with a reason. */
  hydra_policy_output ahead = output(0, at(0.3, 0, 0.3));
  r = tick(machine, &ahead, &pose, &t);
  CHECK(r.event.latched_now && r.event.latched);
  hydra_pose nan_pose = at(NAN, 0, 0.3);
  CHECK_FAILS(hydra_mode_machine_tick(machine, &ahead, &nan_pose, t, &r), HYDRA_INVALID_ARGUMENT,
              "current");
  CHECK(r.command.source == HYDRA_COMMAND_HOLD && r.command.action_dim == 0);
  CHECK(r.event.release == HYDRA_RELEASE_INVALID_INPUT && r.event.detail[0] != '\0');
  CHECK(!hydra_mode_machine_latched(machine));

  /* The clock must not go backwards. */
  CHECK_FAILS(hydra_mode_machine_tick(machine, &dense, &pose, 0.0, &r), HYDRA_INVALID_ARGUMENT,
              "clock");
  hydra_mode_machine_free(machine);

  /* Timeout 0.25 s, no checker, a waypoint never reached: ticks at 0, 0.1,
   * 0.2 follow it, the tick at 0.3 releases it and runs the dense action. */
  config.timeout_s = 0.25;
  CHECK_OK(hydra_mode_machine_create(&config, NULL, &machine));
  if (machine == NULL) return;
  hydra_policy_output far = output(0, at(10, 0, 0.3));
  t = 0.0;
  for (int i = 1; i <= 4; ++i) {
    hydra_pose still = at(0, 0, 0.3);
    r = tick(machine, &far, &still, &t);
    CHECK(r.event.segment_ticks == i);
    CHECK(r.event.release == (i < 4 ? HYDRA_RELEASE_NONE : HYDRA_RELEASE_TIMEOUT));
    CHECK(r.command.source == (i < 4 ? HYDRA_COMMAND_WAYPOINT : HYDRA_COMMAND_DENSE));
  }
  CHECK(fabs(r.event.segment_seconds - 0.3) < 1e-9);
  hydra_mode_machine_reset(machine);
  CHECK(!hydra_mode_machine_latched(machine));
  hydra_mode_machine_free(machine);

  config.timeout_s = -1.0;
  machine = NULL;
  CHECK_FAILS(hydra_mode_machine_create(&config, NULL, &machine), HYDRA_INVALID_ARGUMENT,
              "timeout");
  CHECK(machine == NULL);
}

static void test_scene_errors(void) {
  hydra_scene* scene = NULL;
  CHECK_FAILS(hydra_scene_load("/nonexistent/scene.json", &scene), HYDRA_IO_ERROR,
              "/nonexistent/scene.json");
  const char* bad = "{\"gripper\": [{\"name\": \"g\", \"shape\": \"blob\"}], \"obstacles\": []}";
  CHECK_FAILS(hydra_scene_parse(bad, strlen(bad), &scene), HYDRA_INVALID_ARGUMENT, "blob");
  CHECK(scene == NULL);
  CHECK_FAILS(hydra_scene_parse(NULL, 0, &scene), HYDRA_INVALID_ARGUMENT, "json is NULL");
  CHECK(strcmp(hydra_status_name(HYDRA_CORRUPT), "corrupt") == 0);
  CHECK(strcmp(hydra_status_name(HYDRA_INTERNAL), "internal") == 0);
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s SCENE.json\n", argv[0]);
    return 2;
  }
  hydra_segment_checker* checker = NULL;
  test_scene_and_checker(argv[1], &checker);
  test_mode_machine(checker);
  hydra_segment_checker_free(checker);
  test_scene_errors();
  if (failures > 0) {
    fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  printf("c_api_test: all checks passed\n");
  return 0;
}
