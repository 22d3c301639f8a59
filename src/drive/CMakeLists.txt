# kart_drive: the kart side of the driver without DDS: the command watchdog, the steering along the last path in
# a stop, and the supervisor that applies the driver's safety rules and encodes the setpoints (kart_can's codecs).
add_library(kart_drive STATIC watchdog.cpp supervisor.cpp)
target_link_libraries(kart_drive PUBLIC kart_common kart_can kart_control PRIVATE kart_warnings)

# A standalone probe of the real SocketCAN backend and the watchdog over it, small enough to run inside a minimal VM.
add_executable(kart-can-probe tools/can_probe.cpp)
target_link_libraries(kart-can-probe PRIVATE kart_drive CLI11::CLI11 kart_warnings)
