# hydra_io: the files hydra-rt reads and writes (NumPy .npz archives, the
# event lines of control/live runs) and the episode recorder over them. Above
# hydra_control (event lines name its modes and verdicts); the installed
# hydra_control holds these objects for its EpisodeRecorder.
add_library(hydra_io_objects OBJECT
  npz.cc
  npz_writer.cc
  event_json.cc
  episode_recorder.cc
)
target_include_directories(hydra_io_objects PUBLIC ${PROJECT_SOURCE_DIR}/include
                                            ${PROJECT_SOURCE_DIR}/runtime)
add_library(hydra_io STATIC)
target_link_libraries(hydra_io PUBLIC hydra_io_objects hydra_control_internal)
