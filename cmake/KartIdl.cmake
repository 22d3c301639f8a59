# Runs fastddsgen at build time on the project's IDL files. Generated code goes to the build tree only.
#
# kart_generate_idl(TARGET lib IDL_ROOT dir IDLS a/msg/A.idl ...)
# For idl `pkg/msg/Name.idl`, fastddsgen writes Name.h, Name.cxx, NamePubSubTypes.h and NamePubSubTypes.cxx.
# fastddsgen also re-generates every included file next to its input, so each file is generated in a scratch
# folder of its own and only its four files are copied to <build>/idl_gen/pkg/msg/, which matches the include
# lines fastddsgen writes (`#include "std_msgs/msg/Header.h"`).
# Flags (see the README on Fast DDS pitfalls): -replace (else stale files are kept silently), -cs (else a member
# `pose` of type `Pose` fails to parse), -typeros2 (ROS 2 type names: `pkg::msg::dds_::Name_`), and -t with a
# folder of its own: parallel runs sharing fastddsgen's default temporary folder overwrite each other's files.
find_program(FASTDDSGEN fastddsgen REQUIRED)

function(kart_generate_idl)
  cmake_parse_arguments(G "" "TARGET;IDL_ROOT" "IDLS" ${ARGN})
  set(gen_root ${CMAKE_BINARY_DIR}/idl_gen)
  set(all_sources "")
  foreach(idl IN LISTS G_IDLS)
    get_filename_component(rel_dir ${idl} DIRECTORY)
    get_filename_component(name ${idl} NAME_WE)
    set(out_dir ${gen_root}/${rel_dir})
    set(scratch ${CMAKE_BINARY_DIR}/idl_scratch/${rel_dir}/${name})
    set(outputs ${out_dir}/${name}.h ${out_dir}/${name}.cxx ${out_dir}/${name}PubSubTypes.h ${out_dir}/${name}PubSubTypes.cxx)
    # Every IDL this one may include: a change anywhere regenerates (cheap, and never stale).
    file(GLOB_RECURSE idl_deps CONFIGURE_DEPENDS ${G_IDL_ROOT}/*.idl)
    add_custom_command(
      OUTPUT ${outputs}
      COMMAND ${CMAKE_COMMAND} -E rm -rf ${scratch} ${scratch}.tmp
      COMMAND ${CMAKE_COMMAND} -E make_directory ${scratch} ${scratch}.tmp ${out_dir}
      COMMAND ${FASTDDSGEN} -replace -cs -typeros2 -I ${G_IDL_ROOT} -t ${scratch}.tmp -d ${scratch} ${G_IDL_ROOT}/${idl}
              > ${scratch}.log
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${scratch}/${name}.h ${scratch}/${name}.cxx
              ${scratch}/${name}PubSubTypes.h ${scratch}/${name}PubSubTypes.cxx ${out_dir}
      DEPENDS ${G_IDL_ROOT}/${idl} ${idl_deps}
      COMMENT "fastddsgen ${idl}"
      VERBATIM)
    list(APPEND all_sources ${out_dir}/${name}.cxx ${out_dir}/${name}PubSubTypes.cxx)
  endforeach()
  add_library(${G_TARGET} STATIC ${all_sources})
  target_include_directories(${G_TARGET} SYSTEM PUBLIC ${gen_root})
  target_link_libraries(${G_TARGET} PUBLIC fastrtps fastcdr)
  # Generated code is not ours to lint.
  target_compile_options(${G_TARGET} PRIVATE -w)
endfunction()
