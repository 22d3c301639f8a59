# kart_can: CAN frames, the DBC database and codecs (kart DBC profile, VESC) and bus backends (SocketCAN, UDP).
# No DDS; the rules about what is sent live in kart_drive.
add_library(kart_can STATIC frame.cpp crc8.cpp dbc.cpp codec.cpp vesc.cpp bus.cpp)
target_link_libraries(kart_can PUBLIC kart_common PRIVATE kart_warnings)
