/* hydra-rt C API: policy, mode machine and segment checker for C and any
 * language with a C FFI (ctypes, cffi, Rust, a ROS node).
 *
 *   hydra_policy* policy = NULL;
 *   if (hydra_policy_load("model.hblob", NULL, &policy) != HYDRA_OK) {
 *     fprintf(stderr, "%s\n", hydra_last_error());
 *     return 1;
 *   }
 *   hydra_policy_set_image(policy, "agentview_image", frame, 84, 84, 0);
 *   hydra_policy_set_low_dim(policy, "robot0_eef_pos", eef_pos, 3);
 *   hydra_policy_output out;
 *   hydra_policy_step(policy, &out);
 *   ...
 *   hydra_policy_free(policy);
 *
 * Conventions:
 *   - Objects are opaque handles made by *_load / *_create / *_parse and
 *     released by the matching *_free (NULL is accepted and ignored).
 *   - Fallible calls return a hydra_status. On failure the calling thread's
 *     hydra_last_error() names what was wrong (the input, field or file); a
 *     call that succeeds clears it. Out-parameters are written only on success.
 *   - No C++ exception crosses this API: an unexpected one (for example out of
 *     memory) becomes HYDRA_INTERNAL with its message.
 *   - Handles are not synchronized: use one from one thread at a time, except
 *     hydra_segment_checker_check, which may run on one checker from several
 *     threads at once.
 *   - Quaternions are xyzw; positions in metres; time in seconds.
 * The C++ headers in include/hydra/ hold the full contracts this API wraps
 * (policy.h, mode_machine.h, segment_checker.h, scene.h). */
#ifndef HYDRA_C_API_H_
#define HYDRA_C_API_H_

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hydra/export.h"
#include "hydra/version.h" /* HYDRA_VERSION_*, hydra_version() */

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Status ------------------------------------------------------------ */

/* The first seven mirror hydra::StatusCode value for value. */
typedef enum hydra_status {
  HYDRA_OK = 0,
  HYDRA_INVALID_ARGUMENT = 1,    /* caller input is malformed (NaN, wrong size, unknown name) */
  HYDRA_CORRUPT = 2,             /* a file's bytes disagree with its own format */
  HYDRA_UNSUPPORTED = 3,         /* well-formed, but this build cannot run it */
  HYDRA_NOT_FOUND = 4,           /* a named thing (file, tensor, key) is absent */
  HYDRA_IO_ERROR = 5,            /* the OS refused (open, mmap, read) */
  HYDRA_FAILED_PRECONDITION = 6, /* the call is not valid in the object's current state */
  HYDRA_INTERNAL = 100           /* an unexpected C++ exception (e.g. out of memory) was caught */
} hydra_status;

/* hydra::StatusCodeName's names ("ok", "invalid argument", "corrupt", ...), "internal". */
HYDRA_API const char* hydra_status_name(hydra_status status);

/* The message of this thread's last failed call; "" after a success. Valid
 * until this thread's next call that returns a hydra_status. */
HYDRA_API const char* hydra_last_error(void);

/* ---- Policy ------------------------------------------------------------ */

typedef struct hydra_policy hydra_policy;

typedef struct hydra_policy_options {
  size_t struct_size;     /* sizeof(hydra_policy_options) as the caller compiled it (set by _init):
                             a newer library reads an older caller's shorter struct; a size it
                             does not know is HYDRA_INVALID_ARGUMENT */
  int threads;            /* threads per step (caller's + threads - 1 workers); default 1 */
  bool reference_kernels; /* plain-loop reference kernels instead of the fast ones */
  bool lock_memory;       /* mlock() weights, arena and state at load */
  int pin_first_cpu;      /* >= 0: pin worker i to CPU (pin_first_cpu + i) % CPUs; default -1 */
} hydra_policy_options;

/* The defaults (what passing options = NULL to the loaders uses). */
HYDRA_API void hydra_policy_options_init(hydra_policy_options* options);

/* Loads a blob file (mapped), or a blob in memory (copied: `data` may be freed
 * after the call). options may be NULL. */
HYDRA_API hydra_status hydra_policy_load(const char* path, const hydra_policy_options* options,
                                         hydra_policy** out);
HYDRA_API hydra_status hydra_policy_load_from_memory(const void* data, size_t bytes,
                                                     const hydra_policy_options* options,
                                                     hydra_policy** out);
HYDRA_API void hydra_policy_free(hydra_policy* policy);

typedef enum hydra_input_kind {
  HYDRA_INPUT_IMAGE = 0,  /* uint8 frame, height x width x 3, at the camera's native size */
  HYDRA_INPUT_LOW_DIM = 1 /* float vector of `shape[0]` values */
} hydra_input_kind;

typedef struct hydra_input_info {
  const char* name; /* as in the model config; owned by the policy */
  hydra_input_kind kind;
  int rank;     /* 3 for images ({height, width, 3}), 1 for low-dim ({dim}) */
  int shape[3]; /* shape[i] for i < rank */
  /* Images: the encoding hydra_policy_set_image's frames are ("rgb8" or
   * "bgr8", the config's frame_channels) and the center crop the network
   * sees; "" and 0 for low-dim inputs. */
  const char* encoding;
  int crop_height, crop_width;
} hydra_input_info;

/* Inputs: cameras first, then low-dim inputs, each in config order. */
HYDRA_API int hydra_policy_input_count(const hydra_policy* policy);
/* HYDRA_INVALID_ARGUMENT for an index outside [0, input_count). */
HYDRA_API hydra_status hydra_policy_input(const hydra_policy* policy, int index,
                                          hydra_input_info* out);

/* Sets an input for the following steps. The data are not copied: they must
 * stay valid, and may be rewritten in place, until the last step that reads
 * them; setting a name again replaces its view. An unknown name, or a name of
 * the other kind, is HYDRA_NOT_FOUND naming it and the policy's inputs.
 * row_stride: bytes between rows (0 = width * 3). Sizes and values are
 * checked by hydra_policy_step. */
HYDRA_API hydra_status hydra_policy_set_image(hydra_policy* policy, const char* name,
                                              const uint8_t* data, int height, int width,
                                              size_t row_stride);
HYDRA_API hydra_status hydra_policy_set_low_dim(hydra_policy* policy, const char* name,
                                                const float* data, int size);
/* hydra_policy_set_image for a frame in `encoding`: "rgb8", "bgr8" (3 bytes a
 * pixel), "rgba8", "bgra8" (4; alpha dropped); "mono8" is refused by the step
 * (every model reads colour); NULL means the input info's encoding. An
 * unknown name is HYDRA_INVALID_ARGUMENT listing the known ones. */
HYDRA_API hydra_status hydra_policy_set_frame(hydra_policy* policy, const char* name,
                                              const uint8_t* data, int height, int width,
                                              size_t row_stride, const char* encoding);

#define HYDRA_MAX_ACTION_DIM 16

/* One step's prediction (the mode machine's input). */
typedef struct hydra_policy_output {
  bool has_mode;        /* the policy has a mode head */
  float mode_logits[2]; /* [sparse, dense] */
  int mode;             /* argmax: 0 sparse, 1 dense (1 without a mode head); the mode
                           machine ignores it and applies its own mode rule */
  int action_dim;       /* dense action, e.g. [dpos(3), drot rpy(3), gripper] */
  float action[HYDRA_MAX_ACTION_DIM];
  bool has_waypoint; /* the policy has a waypoint (sparse) head */
  float waypoint_position[3];
  float waypoint_quat_xyzw[4];
  bool has_waypoint_gripper;
  float waypoint_gripper;
} hydra_policy_output;

/* Runs one control tick on the inputs set so far. Every input must be set; a
 * wrong frame size, a NaN/Inf value or a non-finite output is an error naming
 * the input, and for input errors the policy's state is left untouched. The
 * LSTM state resets every reset_every ticks, as in training. */
HYDRA_API hydra_status hydra_policy_step(hydra_policy* policy, hydra_policy_output* out);

/* Zeros the LSTM state and the tick counter (start of an episode). */
HYDRA_API void hydra_policy_reset(hydra_policy* policy);
/* Steps taken since load or the last reset. */
HYDRA_API int64_t hydra_policy_tick(const hydra_policy* policy);

typedef struct hydra_policy_info {
  int action_dim;
  bool has_mode;
  bool has_waypoint;
  int waypoint_dim; /* 7, or 8 with a waypoint gripper; 0 without a waypoint head */
  int gmm_modes;    /* components of a GMM action head; 0 for a deterministic head */
  int reset_every;  /* ticks between LSTM state resets */
  size_t arena_bytes;
  size_t weight_bytes;
} hydra_policy_info;

HYDRA_API void hydra_policy_get_info(const hydra_policy* policy, hydra_policy_info* out);

/* The blob as one JSON object (hydra/policy.h Policy::metadata): blob_version,
 * bytes, checksum, config, metadata (the accuracy table or null). Owned by the
 * policy. */
HYDRA_API const char* hydra_policy_metadata(const hydra_policy* policy);

/* GMM heads: the last step's gmm_modes x action_dim component means (after
 * tanh and the action normalization: robot units) and gmm_modes logits; NULL for deterministic
 * heads, and unless the last step succeeded. Valid until the policy's next step, reset or free. */
HYDRA_API const float* hydra_policy_gmm_means(const hydra_policy* policy);
HYDRA_API const float* hydra_policy_gmm_logits(const hydra_policy* policy);

/* ---- Log ----------------------------------------------------------------- */

typedef enum hydra_log_level { HYDRA_LOG_INFO = 0, HYDRA_LOG_WARNING = 1 } hydra_log_level;

/* `message` is one line, valid during the call; `user` is passed back. */
typedef void (*hydra_log_fn)(hydra_log_level level, const char* message, void* user);

/* Process-wide (hydra/log.h): what the runtime reports, e.g. at every load the
 * blob version, weight and arena bytes, threads and the kernels' CPU level.
 * NULL (the default) reports nothing. */
HYDRA_API void hydra_set_log_callback(hydra_log_fn callback, void* user);

/* ---- Scene and segment checker ------------------------------------------ */

typedef struct hydra_pose {
  double position[3];
  double quat_xyzw[4];
} hydra_pose;

typedef struct hydra_scene hydra_scene;

/* A scene from a JSON file or text (schema in hydra/scene.h); errors name the
 * JSON path of the first problem. */
HYDRA_API hydra_status hydra_scene_load(const char* path, hydra_scene** out);
HYDRA_API hydra_status hydra_scene_parse(const char* json, size_t length, hydra_scene** out);
HYDRA_API void hydra_scene_free(hydra_scene* scene);

typedef struct hydra_segment_checker hydra_segment_checker;

/* A checker for `scene` (which may be freed afterwards) with the gripper
 * inflated by `margin` metres. */
HYDRA_API hydra_status hydra_segment_checker_create(const hydra_scene* scene, double margin,
                                                    hydra_segment_checker** out);
HYDRA_API void hydra_segment_checker_free(hydra_segment_checker* checker);

typedef enum hydra_segment_verdict {
  HYDRA_SEGMENT_FREE = 0,
  HYDRA_SEGMENT_COLLISION = 1,
  HYDRA_SEGMENT_STARTS_IN_CONTACT = 2,
  HYDRA_SEGMENT_OUTSIDE_WORKSPACE = 3
} hydra_segment_verdict;

typedef struct hydra_segment_check {
  hydra_segment_verdict verdict;
  bool safe;              /* verdict == HYDRA_SEGMENT_FREE */
  int piece;              /* path piece of the violation (0 for a single segment) */
  double time_of_contact; /* in [0, 1] along the piece; 1.0 when free */
  const char* obstacle;   /* the obstacle touched, or NULL; owned by the checker */
} hydra_segment_check;

/* "free", "collision", "starts_in_contact", "outside_workspace". */
HYDRA_API const char* hydra_segment_verdict_name(hydra_segment_verdict verdict);

/* Whether the gripper may sweep from `from` to `to` (straight line, shortest
 * rotation). HYDRA_INVALID_ARGUMENT for a non-finite pose or non-unit
 * quaternion; HYDRA_UNSUPPORTED when FCL fails (treat the path as unsafe). */
HYDRA_API hydra_status hydra_segment_checker_check(const hydra_segment_checker* checker,
                                                   const hydra_pose* from, const hydra_pose* to,
                                                   hydra_segment_check* out);

/* ---- Mode machine ------------------------------------------------------ */

typedef struct hydra_controller_params {
  double max_pos_step;  /* m per tick */
  double max_rot_step;  /* rad per tick */
  double pos_tolerance; /* m */
  double rot_tolerance; /* rad */
  bool normalized_output;
  double pos_scale; /* m per unit of normalized output */
  double rot_scale; /* rad per unit of normalized output */
} hydra_controller_params;

typedef enum hydra_controller_preset {
  HYDRA_CONTROLLER_REAL_ROBOT = 0, /* Polymetis at 10 Hz: 0.025 m, 0.25 rad per tick, metric */
  HYDRA_CONTROLLER_SIM = 1         /* robosuite at 20 Hz: 0.05 m, 0.5 rad, normalized */
} hydra_controller_preset;

HYDRA_API void hydra_controller_params_init(hydra_controller_params* params,
                                            hydra_controller_preset preset);

typedef enum hydra_mode_rule_kind {
  HYDRA_MODE_RULE_ARGMAX = 0,    /* sparse unless logit[dense] > logit[sparse] */
  HYDRA_MODE_RULE_HYSTERESIS = 1 /* softmax thresholds enter_sparse / exit_sparse */
} hydra_mode_rule_kind;

typedef enum hydra_unsafe_policy {
  HYDRA_UNSAFE_REJECT = 0, /* an unsafe waypoint is not latched */
  HYDRA_UNSAFE_SHORTEN = 1 /* latch the checker's stop pose before the violation, if safe */
} hydra_unsafe_policy;

typedef struct hydra_mode_machine_config {
  hydra_controller_params controller; /* real robot by default */
  hydra_mode_rule_kind mode_rule;
  double enter_sparse; /* hysteresis thresholds, 0 <= exit <= enter <= 1 */
  double exit_sparse;
  double timeout_s; /* a latched waypoint is released after this long; default 5 */
  hydra_unsafe_policy unsafe;
  bool recheck_while_following; /* re-check the path from the current pose each tick */
} hydra_mode_machine_config;

HYDRA_API void hydra_mode_machine_config_init(hydra_mode_machine_config* config);

typedef struct hydra_mode_machine hydra_mode_machine;

/* `checker` may be NULL (no collision or workspace checks); otherwise it must
 * outlive the machine. HYDRA_INVALID_ARGUMENT for bad parameters. */
HYDRA_API hydra_status hydra_mode_machine_create(const hydra_mode_machine_config* config,
                                                 const hydra_segment_checker* checker,
                                                 hydra_mode_machine** out);
HYDRA_API void hydra_mode_machine_free(hydra_mode_machine* machine);

typedef enum hydra_command_source {
  HYDRA_COMMAND_DENSE = 0,    /* the policy's dense action */
  HYDRA_COMMAND_WAYPOINT = 1, /* the controller's action toward the latched waypoint */
  HYDRA_COMMAND_HOLD = 2      /* error: send no new target (action_dim 0) */
} hydra_command_source;

typedef enum hydra_release_reason {
  HYDRA_RELEASE_NONE = 0,
  HYDRA_RELEASE_REACHED = 1,
  HYDRA_RELEASE_TIMEOUT = 2,
  HYDRA_RELEASE_UNSAFE = 3,
  HYDRA_RELEASE_INVALID_INPUT = 4
} hydra_release_reason;

typedef enum hydra_latch_rejection {
  HYDRA_REJECT_NONE = 0,
  HYDRA_REJECT_NO_WAYPOINT = 1,       /* sparse mode but the policy has no waypoint */
  HYDRA_REJECT_INVALID_WAYPOINT = 2,  /* non-finite or non-unit waypoint */
  HYDRA_REJECT_COLLISION = 3,         /* the path touches an obstacle (check says where) */
  HYDRA_REJECT_STARTS_IN_CONTACT = 4, /* the gripper already touches an obstacle */
  HYDRA_REJECT_OUTSIDE_WORKSPACE = 5, /* the path leaves the workspace */
  HYDRA_REJECT_CHECK_FAILED = 6       /* the checker returned an error (detail) */
} hydra_latch_rejection;

/* "dense", "waypoint", "hold"; the release and rejection names as in
 * hydra/mode_machine.h (e.g. "reached", "collision"). */
HYDRA_API const char* hydra_command_source_name(hydra_command_source source);
HYDRA_API const char* hydra_release_reason_name(hydra_release_reason reason);
HYDRA_API const char* hydra_latch_rejection_name(hydra_latch_rejection rejection);

typedef struct hydra_command {
  hydra_command_source source;
  int action_dim;
  double action[HYDRA_MAX_ACTION_DIM];
} hydra_command;

typedef struct hydra_step_event {
  int mode;            /* the mode rule's decision this tick: 0 sparse, 1 dense */
  bool latched;        /* a waypoint is latched after this tick */
  bool latched_now;    /* it was latched on this tick */
  bool shortened;      /* the latched waypoint is a shortened prediction */
  hydra_pose waypoint; /* the latched waypoint (also on the tick that releases it) */
  hydra_release_reason release;
  hydra_latch_rejection rejection;
  hydra_segment_check check; /* the unsafe check behind a rejection, shortening or unsafe release */
  const char* detail;        /* why, for invalid waypoints/inputs and checker failures, else "";
                                owned by the machine, valid until its next tick */
  int segment_ticks;         /* ticks since latching, the latching tick being 1; 0 if none */
  double segment_seconds;    /* clock time since latching */
} hydra_step_event;

typedef struct hydra_tick_result {
  hydra_command command;
  hydra_step_event event;
} hydra_tick_result;

/* One control tick (see hydra/mode_machine.h): `policy` is this tick's policy
 * output, `current` the end-effector pose, `time_s` the control clock (must
 * not decrease). Fills *out also on error (unless an argument is NULL): a
 * bad policy output, pose or clock returns HYDRA_INVALID_ARGUMENT, releases
 * any waypoint and commands HYDRA_COMMAND_HOLD. (The one exception to
 * "out-parameters only on success".) */
HYDRA_API hydra_status hydra_mode_machine_tick(hydra_mode_machine* machine,
                                               const hydra_policy_output* policy,
                                               const hydra_pose* current, double time_s,
                                               hydra_tick_result* out);
/* Forgets any latched waypoint and the mode rule's history (new episode). */
HYDRA_API void hydra_mode_machine_reset(hydra_mode_machine* machine);
HYDRA_API bool hydra_mode_machine_latched(const hydra_mode_machine* machine);

/* ---- Live loop --------------------------------------------------------- */

/* The robot-side loop (hydra/live_loop.h holds the full contract): a policy,
 * its mode machine and an optional segment checker; observations stored with
 * their stamps as they arrive; one tick per control period returns the
 * command, or a hold with its reason. */
typedef struct hydra_live_loop hydra_live_loop;

typedef enum hydra_hold_reason {
  HYDRA_HOLD_NONE = 0,            /* committed: the mode machine's command */
  HYDRA_HOLD_STALE = 1,           /* an input never arrived or is older than max_age_s */
  HYDRA_HOLD_SKEWED = 2,          /* the input stamps spread over more than max_skew_s */
  HYDRA_HOLD_DEADLINE_MISSED = 3, /* step + mode machine took longer than deadline_s */
  HYDRA_HOLD_INVALID_INPUT = 4,   /* an input was refused (size, NaN, pose, stamp) */
  HYDRA_HOLD_UNSAFE = 5           /* the policy or the mode machine gave no safe command */
} hydra_hold_reason;
#define HYDRA_HOLD_REASONS 6

/* "none", "stale", "skewed", "deadline_missed", "invalid_input", "unsafe". */
HYDRA_API const char* hydra_hold_reason_name(hydra_hold_reason reason);

/* Seconds, never decreasing; `user` is the options' clock_user. */
typedef double (*hydra_clock_fn)(void* user);

typedef struct hydra_live_loop_options {
  size_t struct_size; /* sizeof(hydra_live_loop_options) as the caller compiled it (set by
                         _init): a newer library reads an older caller's shorter struct */
  hydra_policy_options policy;
  hydra_mode_machine_config machine;
  const char* scene_path; /* scene JSON for the segment checker; NULL or "": no checks */
  double margin;          /* checker safety margin (m) */
  double tick_seconds;    /* control time per committed tick; default 0.1 */
  double max_age_s;       /* default 0.15 */
  double max_skew_s;      /* default 0.1 */
  double deadline_s;      /* default 0.08 */
  hydra_clock_fn clock;   /* NULL: a monotonic clock; stamps must be in its time base */
  void* clock_user;
} hydra_live_loop_options;

HYDRA_API void hydra_live_loop_options_init(hydra_live_loop_options* options);

/* options may be NULL (the defaults). HYDRA_INVALID_ARGUMENT for a policy
 * without end-effector pose inputs, bad limits, or a struct_size this library
 * does not know. */
HYDRA_API hydra_status hydra_live_loop_create(const char* blob_path,
                                              const hydra_live_loop_options* options,
                                              hydra_live_loop** out);
HYDRA_API void hydra_live_loop_free(hydra_live_loop* loop);

/* Copy an observation and its stamp into the input's slot (the buffer may be
 * reused at once); `encoding` as for hydra_policy_set_frame. HYDRA_NOT_FOUND for an unknown name;
 * HYDRA_INVALID_ARGUMENT for a malformed frame, a vector of the wrong size or a non-finite stamp,
 * after which ticks hold (invalid input) until a good set. */
HYDRA_API hydra_status hydra_live_loop_set_image(hydra_live_loop* loop, const char* name,
                                                 const uint8_t* data, int height, int width,
                                                 size_t row_stride, const char* encoding,
                                                 double stamp_s);
HYDRA_API hydra_status hydra_live_loop_set_low_dim(hydra_live_loop* loop, const char* name,
                                                   const float* data, int size, double stamp_s);

typedef struct hydra_live_tick {
  hydra_hold_reason hold;     /* HYDRA_HOLD_NONE: committed */
  hydra_tick_result result;   /* the command (on hold: HYDRA_COMMAND_HOLD, a zero delta in dims
                                 0..5 and the last command's gripper dims) and the event */
  hydra_policy_output output; /* the policy's output of a committed tick */
  const char* detail;         /* why it held, else ""; owned by the loop until its next tick */
  double start_s;             /* the clock at the tick's start */
  double elapsed_s;           /* step + mode machine clock time */
  int64_t tick;               /* the committed tick's index, -1 on hold */
} hydra_live_tick;

/* One control tick: HYDRA_OK for a committed tick and for a hold alike
 * (out->hold says which); an error only for NULL arguments. */
HYDRA_API hydra_status hydra_live_loop_tick(hydra_live_loop* loop, hydra_live_tick* out);
/* New episode: policy, mode machine, control time, slots, counters. */
HYDRA_API void hydra_live_loop_reset(hydra_live_loop* loop);

typedef struct hydra_live_counters {
  int64_t ticks;                         /* ticks since create or reset */
  int64_t by_reason[HYDRA_HOLD_REASONS]; /* by hydra_hold_reason; [HYDRA_HOLD_NONE] committed */
} hydra_live_counters;

HYDRA_API void hydra_live_loop_get_counters(const hydra_live_loop* loop, hydra_live_counters* out);
/* The loop's policy, for hydra_policy_input / _get_info; owned by the loop. */
HYDRA_API const hydra_policy* hydra_live_loop_policy(const hydra_live_loop* loop);

#ifdef __cplusplus
}  // extern "C"
#endif

#endif  // HYDRA_C_API_H_
