# fish_embed_files(<target> NAME <symbol> FILES <file>...)
# Creates a static library <target> whose generated .cpp holds each file's bytes, looked up by file name through
#   std::string_view <symbol>(std::string_view name);
# which returns the file's bytes (followed by a NUL that is not part of the view), or a view with data() == nullptr
# when no file has that name (an empty file gives a non-null, empty view).
# The .cpp is generated in the build tree at build time (never committed) and regenerated when a file changes.
set(FISH_EMBED_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/embed_files_run.cmake")

function(fish_embed_files target)
  cmake_parse_arguments(ARG "" "NAME" "FILES" ${ARGN})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/${target}_embedded.cpp")
  set(abs_files "")
  set(names "")
  foreach(f IN LISTS ARG_FILES)
    get_filename_component(af "${f}" ABSOLUTE)
    get_filename_component(name "${f}" NAME)
    # Files are looked up by name alone, so two files with one name would make one of them unreachable.
    if(name IN_LIST names)
      message(FATAL_ERROR "fish_embed_files(${target}): two files are named ${name}")
    endif()
    list(APPEND names "${name}")
    list(APPEND abs_files "${af}")
  endforeach()
  string(REPLACE ";" "|" files_arg "${abs_files}")
  add_custom_command(
    OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} "-DOUT=${out}" "-DSYMBOL=${ARG_NAME}" "-DFILES=${files_arg}" -P "${FISH_EMBED_SCRIPT}"
    DEPENDS ${abs_files} "${FISH_EMBED_SCRIPT}"
    COMMENT "Embedding ${target}"
    VERBATIM)
  add_library(${target} STATIC "${out}")
endfunction()
