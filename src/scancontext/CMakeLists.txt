# scancontext: the Scan Context descriptor and distance (Kim and Kim, IROS 2018), as its
# authors' implementation computes them: a training-free baseline in the same evaluator.
# Torch-free, PCL-free; sees only core and data (scans).
add_library(lidarpr_scancontext STATIC scan_context.cpp)
target_link_libraries(lidarpr_scancontext PUBLIC lidarpr::data lidarpr::core)
lidarpr_set_warnings(lidarpr_scancontext)
add_library(lidarpr::scancontext ALIAS lidarpr_scancontext)
# Header-only part others include without linking scancontext: scan_context.h (ScanContextConfig).
lidarpr_headers(scancontext DEPENDS lidarpr::data_headers lidarpr::core)
