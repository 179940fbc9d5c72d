// deepsig: opens the compilation region of one kernel set. Internal; included (several times,
// hence no include guard) by the headers that compile kernels per set, as
//
//   #define DEEPSIG_KS_ID_ 1            // 0 baseline, 1 avx2, 2 avx512 (3: avx512 + VPOPCNTDQ)
//   #include "deepsig/math/detail/target_begin.hpp"
//   ... kernels in namespace DEEPSIG_KS_NS_ ...
//   #include "deepsig/math/detail/target_end.hpp"
//
// It defines DEEPSIG_KS_NS_ (the namespace of this set's copy: ks_baseline, ks_avx2,
// ks_avx512; different names, hence different mangled names, so copies never merge at link
// time), DEEPSIG_KS_SET_ (the KernelSet), DEEPSIG_KS_VBYTES_ (vector width in bytes) and
// DEEPSIG_KS_PREBROADCAST_ (GEMM A panels stored pre-broadcast: x86 without AVX), and with
// dispatch on, starts a target region: every function defined until target_end.hpp (lambdas
// and template instantiations included) is compiled for the set's instructions, whatever the
// command-line flags (GCC: #pragma GCC target; Clang: #pragma clang attribute, which does not
// define __AVX2__ and friends, so the code inside must not test those macros).
//
// The baseline copy gets no target but, when the flags enable FMA, floating-point contraction
// is turned off in it: a baseline product must give the bits of a build without FMA, also in a
// translation unit compiled with -march=x86-64-v3 or later.
#if !defined(DEEPSIG_KS_ID_)
#error "define DEEPSIG_KS_ID_ before including target_begin.hpp"
#endif

#if DEEPSIG_KS_ID_ == 0
#define DEEPSIG_KS_NS_ ks_baseline
#define DEEPSIG_KS_SET_ ::deepsig::KernelSet::baseline
#define DEEPSIG_KS_VBYTES_ 16
#if defined(__SSE2__) || defined(_M_X64)
#define DEEPSIG_KS_PREBROADCAST_ 1
#else
#define DEEPSIG_KS_PREBROADCAST_ 0
#endif
#if defined(__FMA__) || defined(__AVX512F__)
#define DEEPSIG_KS_REGION_ 1
#if defined(__clang__)
#pragma float_control(push)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=off")
#endif
#endif
#elif DEEPSIG_KS_ID_ == 1
#define DEEPSIG_KS_NS_ ks_avx2
#define DEEPSIG_KS_SET_ ::deepsig::KernelSet::avx2
#define DEEPSIG_KS_VBYTES_ 32
#define DEEPSIG_KS_PREBROADCAST_ 0
#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_REGION_ 2
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe")
#endif
#endif
#elif DEEPSIG_KS_ID_ == 2
#define DEEPSIG_KS_NS_ ks_avx512
#define DEEPSIG_KS_SET_ ::deepsig::KernelSet::avx512
#define DEEPSIG_KS_VBYTES_ 64
#define DEEPSIG_KS_PREBROADCAST_ 0
#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_REGION_ 2
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe")
#endif
#endif
#elif DEEPSIG_KS_ID_ == 3
// AVX-512 with VPOPCNTDQ: only for the motion database's Hamming scan, which picks it when the
// CPU has the instruction (the kernel set is still avx512).
#define DEEPSIG_KS_NS_ ks_avx512vp
#define DEEPSIG_KS_SET_ ::deepsig::KernelSet::avx512
#define DEEPSIG_KS_VBYTES_ 64
#define DEEPSIG_KS_PREBROADCAST_ 0
#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_REGION_ 2
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,avx512vpopcntdq,avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx512vpopcntdq,avx2,fma,bmi,bmi2,popcnt,lzcnt,f16c,movbe")
#endif
#endif
#else
#error "DEEPSIG_KS_ID_ must be 0, 1, 2 or 3"
#endif
