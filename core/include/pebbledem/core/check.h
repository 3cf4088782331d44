#pragma once
// Broken invariants (bugs, not user mistakes) abort loudly with file and line.
// PEBBLEDEM_CHECK is always on; PEBBLEDEM_DCHECK only in debug builds, for hot loops.

namespace pebbledem::internal {
[[noreturn]] void CheckFailed(const char* file,
                              int line,
                              const char* condition,
                              const char* message);
}  // namespace pebbledem::internal

#define PEBBLEDEM_CHECK(condition, message)                                          \
  do {                                                                               \
    if (!(condition)) {                                                              \
      ::pebbledem::internal::CheckFailed(__FILE__, __LINE__, #condition, (message)); \
    }                                                                                \
  } while (false)

#ifdef NDEBUG
#define PEBBLEDEM_DCHECK(condition, message) \
  do {                                       \
  } while (false)
#else
#define PEBBLEDEM_DCHECK(condition, message) PEBBLEDEM_CHECK(condition, message)
#endif
