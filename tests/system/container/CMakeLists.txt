# The container system test (label container): the image from docker/Dockerfile built with podman, and a lap with
# every participant in a container of its own. Added by tests/system/CMakeLists.txt with add_subdirectory(container).
# The first run makes the base image (debootstrap, 1.5 min here) and builds `kart` inside the image: 19.5 min from
# nothing beside the other tests in CI, hence the timeout. Later runs reuse the base image and podman's layers (about
# 40 s when nothing changed, 3-4 min when sources changed: ccache keeps the objects in a build cache).
# The image first, in a test of its own: building is CPU and disk, not loopback, so it runs beside the lockstep
# tests (COST puts it at the front of the queue), but not beside the ones that drive in real time
# (RESOURCE_LOCK realtime_quiet, shared with them: a compile on both cores delays their commands past the watchdog).
add_test(NAME container_image
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_container_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/container-work
          --build-only)
set_tests_properties(container_image PROPERTIES LABELS "system;container" SKIP_RETURN_CODE 77 TIMEOUT 4800
                     COST 100000 RESOURCE_LOCK realtime_quiet FIXTURES_SETUP container_built)
add_test(NAME container_lap
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_container_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/container-work)
# DDS and the simulator's UDP run on the host's loopback (host network): not beside the test that measures it.
set_tests_properties(container_lap PROPERTIES LABELS "system;container" SKIP_RETURN_CODE 77 TIMEOUT 4800
                     RESOURCE_LOCK loopback_traffic ENVIRONMENT "KART_DOMAIN_ID=55" FIXTURES_REQUIRED container_built
                     FIXTURES_SETUP container_image)

# The README's Docker commands with Docker's own engine (docker.io, docker-compose): container_lap's image moved
# over from podman for the lap, and `docker build` of the same Dockerfile, its compiles served by the ccache podman
# just filled (see run_docker_test.sh). After container_lap (the fixture; `ctest -R container_docker` runs it too).
add_test(NAME container_docker
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_docker_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/docker-work)
set_tests_properties(container_docker PROPERTIES LABELS "system;container" SKIP_RETURN_CODE 77 TIMEOUT 2400
                     RESOURCE_LOCK loopback_traffic ENVIRONMENT "KART_DOMAIN_ID=56"
                     FIXTURES_REQUIRED container_image)
