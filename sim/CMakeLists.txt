# hydra_sim: MuJoCo tasks for closed-loop evaluation and the scripted expert
# that demonstrates them (internal; not installed). The MJCF is built in code.
add_library(hydra_sim STATIC
  task_env.cc
  mjcf.cc
  gripper_env.cc
  transport_task.cc
  insert_task.cc
  expert.cc
  demo_writer.cc
  closed_loop.cc
  eval_summary.cc
)
target_include_directories(hydra_sim PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include
                                            ${PROJECT_SOURCE_DIR}/runtime)
target_link_libraries(hydra_sim PUBLIC hydra_io hydra_control_internal mujoco::mujoco
                                PRIVATE Eigen3::Eigen)

# `hydra-rt sim demos` and `hydra-rt sim eval`: registered with the app
# (app/command_registry.h), which links this object library.
add_library(hydra_sim_command OBJECT sim_demos_command.cc sim_eval_command.cc)
target_link_libraries(hydra_sim_command PUBLIC hydra_sim hydra_segment_command)
