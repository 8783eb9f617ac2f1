# lidarpr_headers(<module> [DEPENDS <targets>...]) makes lidarpr::<module>_headers: the
# module's header-only part (config structs, enum name tables, version shims) as a target
# of its own, so that a module that includes those headers without calling the module's
# code (config binds YAML to every module's structs) states the edge without linking the
# library. scripts/check_layering.py counts it as an edge to <module>.
function(lidarpr_headers module)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  add_library(lidarpr_${module}_headers INTERFACE)
  target_link_libraries(lidarpr_${module}_headers INTERFACE ${ARG_DEPENDS})
  set_target_properties(lidarpr_${module}_headers PROPERTIES EXPORT_NAME ${module}_headers)
  add_library(lidarpr::${module}_headers ALIAS lidarpr_${module}_headers)
endfunction()
