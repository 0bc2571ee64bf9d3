# Writes OUT: a C++ source holding every YAML file under ROOT, so the
# binary carries its presets ("tiny", "dram/lpddr4-3200", ...).
file(GLOB_RECURSE files RELATIVE ${ROOT} ${ROOT}/*.yaml)
list(SORT files)
set(body "// Generated from configs/ by cmake/embed_configs.cmake. Do not edit.\n#include <map>\n#include <string>\nnamespace gpusim::config {\nconst std::map<std::string, std::string>& embedded_configs() {\n    static const std::map<std::string, std::string> m = {\n")
foreach(f ${files})
  file(READ ${ROOT}/${f} text)
  string(REGEX REPLACE "\\.yaml$" "" name ${f})
  string(APPEND body "        {\"${name}\", R\"gpusim_yaml(${text})gpusim_yaml\"},\n")
endforeach()
string(APPEND body "    };\n    return m;\n}\n}  // namespace gpusim::config\n")
file(WRITE ${OUT}.tmp "${body}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
