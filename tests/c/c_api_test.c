/* The C API from C: a policy held to its PyTorch reference, scene + segment
 * checker, mode machine, and the error paths.
 *
 * usage: c_api_test SCENE.json FIXTURE_DIR
 * FIXTURE_DIR holds the ctest fixtures (tests/make_fixtures.py) and their
 * references as STEM.cref (tests/c/dump_reference.cc). */
#include "hydra/c_api.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* PyTorch's outputs vs the runtime's: the f32 parity bound (hydra-rt check). */
#define PARITY_TOLERANCE 1e-4

/* A parity reference as dump_reference.cc writes it. */
enum { kMaxInputs = 8, kOutputs = 5 };
enum { kAction, kModeLogits, kWaypoint, kGmmMeans, kGmmLogits };
typedef struct reference {
  int ticks, inputs;
  int input_bytes[kMaxInputs];
  int output_floats[kOutputs]; /* per tick; 0: absent */
  size_t tick_bytes;
  unsigned char* data;
} reference;

static char* join(const char* dir, const char* name) {
  char* path = malloc(strlen(dir) + strlen(name) + 2);
  sprintf(path, "%s/%s", dir, name);
  return path;
}

/* The whole file at `path` (NULL if unreadable); *size its length. */
static unsigned char* read_file(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  if (f == NULL) return NULL;
  fseek(f, 0, SEEK_END);
  *size = (size_t)ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char* data = malloc(*size);
  if (fread(data, 1, *size, f) != *size) {
    free(data);
    data = NULL;
  }
  fclose(f);
  return data;
}

static int read_reference(const char* path, reference* ref) {
  size_t size = 0;
  unsigned char* file = read_file(path, &size);
  CHECK(file != NULL && size > 12 && memcmp(file, "HYC1", 4) == 0);
  if (file == NULL || size <= 12 || memcmp(file, "HYC1", 4) != 0) return 0;
  const unsigned char* p = file + 4;
  int32_t v;
#define NEXT() (memcpy(&v, p, 4), p += 4, (int)v)
  ref->ticks = NEXT();
  ref->inputs = NEXT();
  CHECK(ref->inputs > 0 && ref->inputs <= kMaxInputs);
  ref->tick_bytes = 0;
  for (int i = 0; i < ref->inputs && i < kMaxInputs; ++i) {
    ref->input_bytes[i] = NEXT();
    ref->tick_bytes += (size_t)ref->input_bytes[i];
  }
  CHECK(NEXT() == kOutputs);
  for (int i = 0; i < kOutputs; ++i) {
    ref->output_floats[i] = NEXT();
    ref->tick_bytes += 4 * (size_t)ref->output_floats[i];
  }
#undef NEXT
  const size_t header = (size_t)(p - file);
  CHECK(size == header + (size_t)ref->ticks * ref->tick_bytes);
  ref->data = malloc(size - header);
  memcpy(ref->data, p, size - header);
  free(file);
  return size == header + (size_t)ref->ticks * ref->tick_bytes;
}

/* Points every input of `policy` at tick `t` of `ref`. */
static void set_inputs(hydra_policy* policy, const reference* ref, int t) {
  const unsigned char* p = ref->data + (size_t)t * ref->tick_bytes;
  for (int i = 0; i < ref->inputs; ++i) {
    hydra_input_info in;
    CHECK_OK(hydra_policy_input(policy, i, &in));
    if (in.kind == HYDRA_INPUT_IMAGE) {
      CHECK_OK(hydra_policy_set_image(policy, in.name, p, in.shape[0], in.shape[1], 0));
    } else {
      CHECK_OK(hydra_policy_set_low_dim(policy, in.name, (const float*)p, in.shape[0]));
    }
    p += ref->input_bytes[i];
  }
}

/* Tick `t`'s recorded output `which`, or NULL when the policy has none. */
static const float* expected(const reference* ref, int t, int which) {
  if (ref->output_floats[which] == 0) return NULL;
  const unsigned char* p = ref->data + (size_t)t * ref->tick_bytes;
  for (int i = 0; i < ref->inputs; ++i) p += ref->input_bytes[i];
  for (int i = 0; i < which; ++i) p += 4 * (size_t)ref->output_floats[i];
  return (const float*)p;
}

static double max_error(const float* got, const float* want, int n) {
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = fabs((double)got[i] - (double)want[i]);
    worst = d > worst || isnan(d) ? d : worst;
  }
  return worst;
}

static int same_output(const hydra_policy_output* a, const hydra_policy_output* b) {
  return memcmp(a->action, b->action, sizeof(a->action)) == 0 &&
         memcmp(a->mode_logits, b->mode_logits, sizeof(a->mode_logits)) == 0 &&
         memcmp(a->waypoint_position, b->waypoint_position, sizeof(a->waypoint_position)) == 0 &&
         memcmp(a->waypoint_quat_xyzw, b->waypoint_quat_xyzw, sizeof(a->waypoint_quat_xyzw)) == 0 &&
         a->waypoint_gripper == b->waypoint_gripper;
}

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

/* small_two_camera: two cameras, three low-dim inputs, mode + waypoint
 * heads. Every tick of its reference through the C API, then reset, load
 * from memory, and the mode machine fed with its real outputs. */
/* Keeps the first log line, "level: message", in `user` (512 bytes, "" at first). */
static void copy_log(hydra_log_level level, const char* message, void* user) {
  char* line = (char*)user;
  if (line[0] == '\0')
    snprintf(line, 512, "%s: %s", level == HYDRA_LOG_INFO ? "info" : "warning", message);
}

static void test_policy_parity(const char* dir) {
  char* blob = join(dir, "small_two_camera.hblob");
  char* ref_path = join(dir, "small_two_camera.cref");
  reference ref;
  hydra_policy* policy = NULL;
  hydra_policy_options options;
  hydra_policy_options_init(&options);
  CHECK(options.threads == 1 && !options.reference_kernels && options.pin_first_cpu == -1);
  CHECK(options.struct_size == sizeof(options));
  CHECK(strcmp(hydra_version(), HYDRA_VERSION_STRING) == 0);
  options.struct_size = 3;
  CHECK_FAILS(hydra_policy_load(blob, &options, &policy), HYDRA_INVALID_ARGUMENT,
              "options struct_size 3 is not one this library");
  options.struct_size = sizeof(options);
  char log[512] = "";
  hydra_set_log_callback(copy_log, log);
  CHECK_OK(hydra_policy_load(blob, &options, &policy));
  hydra_set_log_callback(NULL, NULL);
  CHECK(strstr(log, "info: loaded ") == log && strstr(log, ", 1 thread(s), fast kernels") != NULL);
  if (policy != NULL) {
    const char* meta = hydra_policy_metadata(policy);
    CHECK(strncmp(meta, "{\"blob_version\": ", 17) == 0 && strstr(meta, ", \"bytes\": ") != NULL);
    CHECK(strstr(meta, "\"checksum\": \"crc32:") != NULL && strstr(meta, "\"config\": {") != NULL);
  }
  if (policy == NULL || !read_reference(ref_path, &ref)) return;

  static const char* names[] = {"image", "ego_image", "ee_position", "ee_orientation",
                                "gripper_pos"};
  static const int dims[] = {0, 0, 3, 4, 1};
  CHECK(hydra_policy_input_count(policy) == 5 && ref.inputs == 5);
  for (int i = 0; i < 5; ++i) {
    hydra_input_info in;
    CHECK_OK(hydra_policy_input(policy, i, &in));
    CHECK(strcmp(in.name, names[i]) == 0);
    if (i < 2) {
      CHECK(in.kind == HYDRA_INPUT_IMAGE && in.rank == 3);
      CHECK(in.shape[0] == 48 && in.shape[1] == 64 && in.shape[2] == 3);
      CHECK(strcmp(in.encoding, i == 0 ? "rgb8" : "bgr8") == 0);
      CHECK(in.crop_height == 40 && in.crop_width == 56);
    } else {
      CHECK(in.kind == HYDRA_INPUT_LOW_DIM && in.rank == 1 && in.shape[0] == dims[i]);
    }
  }
  hydra_policy_info info;
  hydra_policy_get_info(policy, &info);
  CHECK(info.action_dim == 7 && info.has_mode && info.has_waypoint && info.waypoint_dim == 8);
  CHECK(info.gmm_modes == 0 && info.reset_every == 10 && info.arena_bytes > 0);
  CHECK(ref.output_floats[kAction] == 7 && ref.output_floats[kModeLogits] == 2 &&
        ref.output_floats[kWaypoint] == 8);

  /* Every tick (resets at 0, 10, 20 included) within the parity bound. */
  hydra_policy_output first, out;
  double worst = 0.0;
  for (int t = 0; t < ref.ticks; ++t) {
    set_inputs(policy, &ref, t);
    CHECK_OK(hydra_policy_step(policy, &out));
    if (t == 0) first = out;
    float waypoint[8];
    memcpy(waypoint, out.waypoint_position, sizeof(out.waypoint_position));
    memcpy(waypoint + 3, out.waypoint_quat_xyzw, sizeof(out.waypoint_quat_xyzw));
    waypoint[7] = out.waypoint_gripper;
    const double errors[] = {max_error(out.action, expected(&ref, t, kAction), 7),
                             max_error(out.mode_logits, expected(&ref, t, kModeLogits), 2),
                             max_error(waypoint, expected(&ref, t, kWaypoint), 8)};
    for (int i = 0; i < 3; ++i) worst = errors[i] > worst || isnan(errors[i]) ? errors[i] : worst;
    const float* logits = expected(&ref, t, kModeLogits);
    CHECK(out.mode == (logits[1] > logits[0] ? 1 : 0));
    CHECK(out.has_mode && out.has_waypoint && out.has_waypoint_gripper && out.action_dim == 7);
  }
  CHECK(worst <= PARITY_TOLERANCE);
  printf("small_two_camera: %d ticks, max |C API - PyTorch| = %.3g\n", ref.ticks, worst);
  CHECK(hydra_policy_tick(policy) == ref.ticks);
  CHECK(hydra_policy_gmm_means(policy) == NULL);

  /* Reset: the first tick again, bitwise. */
  hydra_policy_reset(policy);
  CHECK(hydra_policy_tick(policy) == 0);
  set_inputs(policy, &ref, 0);
  CHECK_OK(hydra_policy_step(policy, &out));
  CHECK(same_output(&out, &first));

  /* The same blob from memory (copied at load: the buffer is freed first). */
  size_t size = 0;
  unsigned char* bytes = read_file(blob, &size);
  CHECK(bytes != NULL);
  hydra_policy* from_memory = NULL;
  CHECK_OK(hydra_policy_load_from_memory(bytes, size, NULL, &from_memory));
  free(bytes);
  if (from_memory != NULL) {
    set_inputs(from_memory, &ref, 0);
    CHECK_OK(hydra_policy_step(from_memory, &out));
    CHECK(same_output(&out, &first));
  }
  hydra_policy_free(from_memory);

  /* Options reach the runtime: 2 threads give the same bits, the reference
   * kernels the same outputs within the parity bound, 0 threads an error. */
  hydra_policy* other = NULL;
  options.threads = 2;
  CHECK_OK(hydra_policy_load(blob, &options, &other));
  if (other != NULL) {
    set_inputs(other, &ref, 0);
    CHECK_OK(hydra_policy_step(other, &out));
    CHECK(same_output(&out, &first));
  }
  hydra_policy_free(other);
  other = NULL;
  options.threads = 1;
  options.reference_kernels = true;
  CHECK_OK(hydra_policy_load(blob, &options, &other));
  if (other != NULL) {
    set_inputs(other, &ref, 0);
    CHECK_OK(hydra_policy_step(other, &out));
    CHECK(max_error(out.action, first.action, 7) <= PARITY_TOLERANCE);
    CHECK(max_error(out.mode_logits, first.mode_logits, 2) <= PARITY_TOLERANCE);
  }
  hydra_policy_free(other);
  other = NULL;
  options.threads = 0;
  CHECK_FAILS(hydra_policy_load(blob, &options, &other), HYDRA_INVALID_ARGUMENT,
              "threads must be in [1, 64], got 0");
  CHECK(other == NULL);

  /* The mode machine on the policy's real outputs: dense ticks pass the
   * action through, sparse ones command the controller, every tick ok. */
  hydra_mode_machine_config config;
  hydra_mode_machine_config_init(&config);
  hydra_mode_machine* machine = NULL;
  CHECK_OK(hydra_mode_machine_create(&config, NULL, &machine));
  hydra_policy_reset(policy);
  hydra_pose pose = at(0, 0, 0.3);
  double time_s = 0.0;
  for (int t = 0; t < ref.ticks && machine != NULL; ++t) {
    set_inputs(policy, &ref, t);
    CHECK_OK(hydra_policy_step(policy, &out));
    const hydra_tick_result r = tick(machine, &out, &pose, &time_s);
    CHECK(r.command.source != HYDRA_COMMAND_HOLD && r.command.action_dim == 7);
    if (r.command.source == HYDRA_COMMAND_DENSE) {
      for (int i = 0; i < 7; ++i) CHECK(r.command.action[i] == (double)out.action[i]);
    }
    CHECK(r.event.latched == hydra_mode_machine_latched(machine));
  }
  hydra_mode_machine_free(machine);
  hydra_policy_free(policy);
  free(ref.data);
  free(ref_path);
  free(blob);
}

/* small_gmm: a GMM head's means and logits per tick; the action is the mean
 * of the component with the highest logit. */
static void test_gmm(const char* dir) {
  char* blob = join(dir, "small_gmm.hblob");
  char* ref_path = join(dir, "small_gmm.cref");
  reference ref;
  hydra_policy* policy = NULL;
  CHECK_OK(hydra_policy_load(blob, NULL, &policy));
  if (policy == NULL || !read_reference(ref_path, &ref)) return;
  hydra_policy_info info;
  hydra_policy_get_info(policy, &info);
  CHECK(info.gmm_modes == 5 && info.action_dim == 7 && !info.has_mode && !info.has_waypoint);
  CHECK(ref.output_floats[kGmmMeans] == 35 && ref.output_floats[kGmmLogits] == 5);
  double worst = 0.0;
  for (int t = 0; t < ref.ticks; ++t) {
    set_inputs(policy, &ref, t);
    hydra_policy_output out;
    CHECK_OK(hydra_policy_step(policy, &out));
    const float* means = hydra_policy_gmm_means(policy);
    const float* logits = hydra_policy_gmm_logits(policy);
    CHECK(means != NULL && logits != NULL);
    if (means == NULL || logits == NULL) break;
    const double e1 = max_error(means, expected(&ref, t, kGmmMeans), 35);
    const double e2 = max_error(logits, expected(&ref, t, kGmmLogits), 5);
    worst = e1 > worst || isnan(e1) ? e1 : worst;
    worst = e2 > worst || isnan(e2) ? e2 : worst;
    int best = 0;
    for (int k = 1; k < 5; ++k) best = logits[k] > logits[best] ? k : best;
    CHECK(memcmp(out.action, means + 7 * best, 7 * sizeof(float)) == 0);
    CHECK(!out.has_mode && out.mode == 1 && !out.has_waypoint);
  }
  CHECK(worst <= PARITY_TOLERANCE);
  printf("small_gmm: %d ticks, max |C API - PyTorch| (means, logits) = %.3g\n", ref.ticks, worst);
  hydra_policy_reset(policy);
  CHECK(hydra_policy_gmm_means(policy) == NULL);
  hydra_policy_free(policy);
  free(ref.data);
  free(ref_path);
  free(blob);
}

static void test_policy_errors(const char* dir) {
  hydra_policy* policy = NULL;
  CHECK_FAILS(hydra_policy_load("/nonexistent/m.hblob", NULL, &policy), HYDRA_NOT_FOUND,
              "/nonexistent/m.hblob");
  CHECK(policy == NULL);
  CHECK_FAILS(hydra_policy_load(NULL, NULL, &policy), HYDRA_INVALID_ARGUMENT, "path is NULL");
#ifndef __SANITIZE_ADDRESS__ /* ASan's operator new aborts instead of throwing */
  /* A C++ exception (here std::bad_alloc for a 2^62-byte copy) becomes a status. */
  const unsigned char tiny[16] = {0};
  CHECK_FAILS(hydra_policy_load_from_memory(tiny, (size_t)1 << 62, NULL, &policy), HYDRA_INTERNAL,
              "hydra_policy_load_from_memory: out of memory");
  CHECK(policy == NULL);
#endif

  /* Corrupt bytes from memory: a flipped byte mid-blob, and a blob cut short. */
  char* blob = join(dir, "small_two_camera.hblob");
  size_t size = 0;
  unsigned char* bytes = read_file(blob, &size);
  CHECK(bytes != NULL && size > 4096);
  if (bytes == NULL) return;
  bytes[size / 2] ^= 0x40;
  CHECK_FAILS(hydra_policy_load_from_memory(bytes, size, NULL, &policy), HYDRA_CORRUPT,
              "checksum mismatch");
  CHECK(policy == NULL);
  bytes[size / 2] ^= 0x40;
  CHECK_FAILS(hydra_policy_load_from_memory(bytes, 100, NULL, &policy), HYDRA_CORRUPT,
              "shorter than the 128-byte header");
  CHECK(policy == NULL);

  CHECK_OK(hydra_policy_load_from_memory(bytes, size, NULL, &policy));
  free(bytes);
  free(blob);
  if (policy == NULL) return;
  CHECK(hydra_last_error()[0] == '\0'); /* a success clears the last error */

  hydra_input_info in;
  CHECK_FAILS(hydra_policy_input(policy, 5, &in), HYDRA_INVALID_ARGUMENT, "index 5");
  const float position[3] = {0.1f, 0.2f, 0.3f};
  CHECK_FAILS(hydra_policy_set_low_dim(policy, "eef_pos", position, 3), HYDRA_NOT_FOUND,
              "'eef_pos'; the policy reads: image, ego_image, ee_position");
  CHECK_FAILS(hydra_policy_set_image(policy, "ee_position", (const uint8_t*)position, 1, 1, 0),
              HYDRA_NOT_FOUND, "no image input 'ee_position'");

  /* Missing inputs, then a wrong frame size, then NaN: each names the input,
   * and the failed steps leave the tick counter alone. */
  static uint8_t frame[48 * 64 * 3];
  const float orientation[4] = {0, 0, 0, 1}, gripper[1] = {0.5f};
  hydra_policy_output out;
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_position", position, 3));
  CHECK_FAILS(hydra_policy_step(policy, &out), HYDRA_INVALID_ARGUMENT,
              "'image' (camera) is missing");
  CHECK_OK(hydra_policy_set_image(policy, "image", frame, 48, 64, 0));
  CHECK_OK(hydra_policy_set_image(policy, "ego_image", frame, 48, 60, 0));
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_orientation", orientation, 4));
  CHECK_OK(hydra_policy_set_low_dim(policy, "gripper_pos", gripper, 1));
  CHECK_FAILS(hydra_policy_step(policy, &out), HYDRA_INVALID_ARGUMENT, "ego_image");
  CHECK_OK(hydra_policy_set_image(policy, "ego_image", frame, 48, 64, 0));
  const float nan_position[3] = {0.1f, NAN, 0.3f};
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_position", nan_position, 3));
  CHECK_FAILS(hydra_policy_step(policy, &out), HYDRA_INVALID_ARGUMENT, "ee_position");
  CHECK(hydra_policy_tick(policy) == 0);
  CHECK_OK(hydra_policy_set_low_dim(policy, "ee_position", position, 3));
  CHECK_OK(hydra_policy_step(policy, &out));
  CHECK(hydra_policy_tick(policy) == 1);
  CHECK_FAILS(hydra_policy_step(NULL, &out), HYDRA_INVALID_ARGUMENT, "policy is NULL");
  hydra_policy_free(policy);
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
  if (argc != 3) {
    fprintf(stderr, "usage: %s SCENE.json FIXTURE_DIR\n", argv[0]);
    return 2;
  }
  test_policy_parity(argv[2]);
  test_gmm(argv[2]);
  test_policy_errors(argv[2]);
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
