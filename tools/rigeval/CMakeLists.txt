# rigeval's compiled helpers (the `rigeval` dispatcher and its subcommands are Python beside
# this file). rigeval_saave: the SAAVE evaluation of `rigeval saave` (saave.py), run through
# rigsaave_core, the code of the rigsaave tool (docs/saave-evaluation.md).
add_executable(rigeval_saave saave_main.cpp saave_eval.cpp saave_lever_study.cpp)
target_include_directories(rigeval_saave PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rigeval_saave PRIVATE rigsaave_core tumble_cli yaml-cpp)
tumble_set_warnings(rigeval_saave)
tumble_apply_sanitizers(rigeval_saave)

# rigeval_scans: an LCM log's RS-16 scans with per-point times, cut by rigmap's ScanAssembler,
# for KISS-ICP in `rigeval slam` (slam.py, kiss.py; docs/slam-evaluation.md).
if(TARGET rigmap_core)
  add_executable(rigeval_scans scans.cpp)
  target_link_libraries(rigeval_scans PRIVATE rigmap_core tumble_io tumble_cli)
  tumble_set_warnings(rigeval_scans)
endif()
