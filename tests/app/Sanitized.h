#pragma once
/// Whether the tests are built with AddressSanitizer, which reserves terabytes of address space
/// (so an address-space limit cannot be set on a child) and slows allocation-heavy runs.

namespace dpslam::test {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif
#else
constexpr bool kAsan = false;
#endif

}  // namespace dpslam::test
