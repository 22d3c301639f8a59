# kart_can: CAN frames, the DBC database and codecs (kart DBC profile, VESC), bus backends (SocketCAN, UDP)
# and the command watchdog (with the steering of its stop, from kart_control). No DDS.
add_library(kart_can STATIC frame.cpp crc8.cpp dbc.cpp codec.cpp vesc.cpp bus.cpp watchdog.cpp)
target_link_libraries(kart_can PUBLIC kart_common kart_control PRIVATE kart_warnings)

# A standalone probe of the real SocketCAN backend, small enough to run inside a minimal VM.
add_executable(kart-can-probe tools/can_probe.cpp)
target_link_libraries(kart-can-probe PRIVATE kart_can CLI11::CLI11 kart_warnings)
