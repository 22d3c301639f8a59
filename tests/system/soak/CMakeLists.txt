# The soak test (label soak): scripts/soak drives lockstep laps for 5 minutes and fails when a participant's memory
# or drop counts grow. Lockstep here, not real time: it pushes several times more frames per minute through the
# stack than real time does (a leak per frame shows sooner), and its drop counts do not depend on how loaded the
# machine is, while ctest runs other tests beside it. The hour-long runs of both modes are documented in the README.
add_test(NAME soak_lockstep
  COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/soak --minutes 5 --mode lockstep --domain 67
          --kart $<TARGET_FILE:kart> --out ${CMAKE_CURRENT_BINARY_DIR}/soak-lockstep)
# DDS and UDP on loopback: not at the same time as the test that measures loopback bytes.
set_tests_properties(soak_lockstep PROPERTIES LABELS "system;soak" TIMEOUT 900
  RESOURCE_LOCK loopback_traffic ENVIRONMENT "KART_PROFILES=${CMAKE_SOURCE_DIR}/profiles")
