// Built by tests/CMakeLists.txt with an instruction-set flag (-march=x86-64-v3 or -v4) and run
// once at configure time: exit code 0 means this compiler can target the set and this machine
// can run it, so the GEMM and RBM tests are also built for it.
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
