// deepsig: closes the region opened by target_begin.hpp (internal; no include guard).
#if defined(DEEPSIG_KS_REGION_)
#if DEEPSIG_KS_REGION_ == 1
#if defined(__clang__)
#pragma float_control(pop)
#elif defined(__GNUC__)
#pragma GCC pop_options
#endif
#else
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif
#undef DEEPSIG_KS_REGION_
#endif
#undef DEEPSIG_KS_NS_
#undef DEEPSIG_KS_SET_
#undef DEEPSIG_KS_VBYTES_
#undef DEEPSIG_KS_PREBROADCAST_
