# Run as `cmake -DINPUT=file.css -DOUTPUT=file.cpp -DSYMBOL=ns::name -P embed_stylesheet.cmake`
# (gantrycal_embed_stylesheet, GantrycalEmbedStylesheet.cmake): writes OUTPUT, a C++ source that
# defines `extern const char name[]` in namespace ns with the stylesheet as one line: its
# /* comments */ dropped, and every line break with the spaces and tabs around it. CSS needs no
# line breaks, and the page has always carried its stylesheet on one line; a comment must
# therefore stand on lines of its own (the spaces before a comment within a line would stay).
foreach(var INPUT OUTPUT SYMBOL)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "embed_stylesheet.cmake: -D${var}=... is missing")
  endif()
endforeach()
if(NOT SYMBOL MATCHES "^(.+)::([A-Za-z_][A-Za-z0-9_]*)$")
  message(FATAL_ERROR "embed_stylesheet.cmake: SYMBOL '${SYMBOL}' is not namespace::name")
endif()
set(namespace ${CMAKE_MATCH_1})
set(name ${CMAKE_MATCH_2})

file(READ ${INPUT} css)
string(REGEX REPLACE "/\\*([^*]|\\*+[^*/])*\\*+/" "" css "${css}")
string(REGEX REPLACE "[ \t\r]*\n[ \t\r]*" "" css "${css}")
# The raw string's delimiter must not occur in it.
if(css MATCHES "\\)css\"")
  message(FATAL_ERROR "embed_stylesheet.cmake: ${INPUT} holds ')css\"', the generated literal's delimiter")
endif()

get_filename_component(root ${CMAKE_CURRENT_LIST_DIR} DIRECTORY)
file(RELATIVE_PATH shown ${root} ${INPUT})
file(WRITE ${OUTPUT}
  "// Generated from ${shown} by cmake/embed_stylesheet.cmake when it changes: edit that file.\n"
  "namespace ${namespace} {\n"
  "extern const char ${name}[];\n"
  "const char ${name}[] = R\"css(${css})css\";\n"
  "}  // namespace ${namespace}\n")
