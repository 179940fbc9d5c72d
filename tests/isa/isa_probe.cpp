// Built by tests/CMakeLists.txt with an instruction-set flag (-march=native, or -march=x86-64-v4
// for the ODR test) and run once at configure time: exit code 0 means this compiler can target
// the flag with AVX2 or AVX-512 and this machine can run it, so the compile-time ("native.")
// tests are built, or the ODR test's AVX-512 translation unit gets its flag.
int main() {
#if defined(__AVX512F__)
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                 __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq")
             ? 0
             : 1;
#elif defined(__AVX2__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 0 : 1;
#else
  return 1;
#endif
}
