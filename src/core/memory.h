#pragma once
/// \file
/// Process-wide settings of the C library's allocator.

namespace lidarpr {

/// Keeps freed heap memory in the process instead of handing it back to the kernel after
/// every large free: with glibc, blocks below 32 MiB come from the heap rather than from
/// their own mmap, and the heap is trimmed only when more than 256 MiB are free at its top.
/// The scan pipeline allocates and frees about 10 MB of buffers per scan; without this,
/// glibc returns them to the kernel each time and every page faults in again, which on the
/// project's VMs cost as much as the computation itself (docs/benchmarks.md, projection).
/// Call once at the start of main(), before threads start. No effect with other C libraries.
void retain_freed_memory();

}  // namespace lidarpr
