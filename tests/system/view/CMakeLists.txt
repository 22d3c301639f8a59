# `kart view` against the whole stack (kart up --sim --lockstep): the frames it writes, the endpoints it announces,
# the error without a display, and the window under Xvfb when installed.
if(TARGET kart_viz)
  kart_add_gtest(NAME test_view SOURCES test_view.cpp LIBS kart_test_support kart_dds kart_viz opencv_imgcodecs
                 LABELS "system" TIMEOUT 900)
  # UDP traffic on loopback: not at the same time as the test that measures loopback bytes.
  set_tests_properties(test_view PROPERTIES RESOURCE_LOCK loopback_traffic)
endif()
