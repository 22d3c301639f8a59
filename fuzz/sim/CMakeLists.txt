kart_add_fuzzer(NAME sim_track_loader_fuzz SOURCES track_loader_fuzz.cpp LIBS kart_sim)
kart_add_fuzzer(NAME sim_config_fuzz SOURCES config_fuzz.cpp LIBS kart_common)
