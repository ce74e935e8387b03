# Runs sample_app under Xvfb (Mesa's software OpenGL) to write a screenshot, then checks it.
# -DAPP=... -DCHECKER=... -DOUT=file.png -DWIDTH=.. -DHEIGHT=.. -DARGS="a;b;c" -DCOLORS="red;blue"
# optional -DEXPECT_STDERR=regex (an error the app must report, and still exit cleanly).
find_program(XVFB_RUN xvfb-run)
if(NOT XVFB_RUN)
  message(FATAL_ERROR "xvfb-run not found: run scripts/setup.sh (package xvfb)")
endif()
file(REMOVE ${OUT})
set(ENV{LIBGL_ALWAYS_SOFTWARE} 1)
# In sanitizer builds: Mesa's driver leaks at exit and is unloaded before LeakSanitizer can name
# it, so leak checking is off for this process only (ASan's other checks stay on; the app's own
# state is leak-checked in sample_app_tests).
set(ENV{ASAN_OPTIONS} "$ENV{ASAN_OPTIONS}:detect_leaks=0")
execute_process(
  COMMAND ${XVFB_RUN} -a -s "-screen 0 ${WIDTH}x${HEIGHT}x24"
          ${APP} ${ARGS} --width ${WIDTH} --height ${HEIGHT} --screenshot ${OUT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sample_app exited with ${rc}")
endif()
if(DEFINED EXPECT_STDERR AND NOT err MATCHES "${EXPECT_STDERR}")
  message(FATAL_ERROR "sample_app did not report '${EXPECT_STDERR}' on stderr")
endif()
if(NOT out MATCHES "UI panel ([0-9]+) px")
  message(FATAL_ERROR "sample_app did not say where its UI panel is")
endif()
set(panel ${CMAKE_MATCH_1})
execute_process(COMMAND ${CHECKER} ${OUT} ${WIDTH} ${HEIGHT} ${panel} ${COLORS}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the screenshot ${OUT} failed its check")
endif()
