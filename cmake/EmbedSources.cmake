# Concatenates INPUTS (a ;-list of files) into OUTPUT as a C++ raw string literal body,
# to be included as:  const char* text = R"__drape__( #include "x.inc" )__drape__";
# (the .inc holds the delimiters itself, so it is included as an expression).
set(content "")
foreach(f IN LISTS INPUTS)
  file(READ ${f} body)
  get_filename_component(name ${f} NAME)
  if(LABEL_FILES)  # a "// ---- file ----" line before each file (C-like sources only)
    string(APPEND content "// ---- ${name} ----\n")
  endif()
  string(APPEND content "${body}\n")
endforeach()
file(WRITE ${OUTPUT}.tmp "R\"__drape__(${content})__drape__\"\n")
file(RENAME ${OUTPUT}.tmp ${OUTPUT})
