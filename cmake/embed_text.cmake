# cmake -DINPUT=file -DOUTPUT=file.cc -DNAME=Function -DNAMESPACE=ns -P embed_text.cmake
# Writes a C++ source whose function NAMESPACE::NAME() returns INPUT's text, as raw string
# literals of at most 60,000 characters each (ISO C++ compilers need only take 65,536).
file(READ "${INPUT}" text)
string(LENGTH "${text}" length)
set(out "// Generated from ${INPUT} by cmake/embed_text.cmake; do not edit.\n")
string(APPEND out "#include <string>\n\nnamespace ${NAMESPACE} {\n\nstd::string ${NAME}() {\n")
string(APPEND out "  std::string text;\n  text.reserve(${length});\n")
set(chunk 60000)
set(at 0)
while(at LESS length)
  string(SUBSTRING "${text}" ${at} ${chunk} piece)
  string(APPEND out "  text += R\"PEBBLEDEMTEXT(${piece})PEBBLEDEMTEXT\";\n")
  math(EXPR at "${at} + ${chunk}")
endwhile()
string(APPEND out "  return text;\n}\n\n}  // namespace ${NAMESPACE}\n")
file(WRITE "${OUTPUT}.part" "${out}")
file(RENAME "${OUTPUT}.part" "${OUTPUT}")
