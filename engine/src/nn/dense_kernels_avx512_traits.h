// The AVX-512 vector type V of dense_kernels_impl.h, shared by the AVX-512
// and the AVX512-BF16 kernel files (each includes it inside its own namespace,
// after <immintrin.h>). Not a header of the library.

struct V {
  using Reg = __m512;
  static constexpr int kWidth = 16, kAccumulators = 24, kBigTile = 4, kDotColumns = 8;
  static Reg zero() { return _mm512_setzero_ps(); }
  static Reg set1(float value) { return _mm512_set1_ps(value); }
  static Reg load(const float* p) { return _mm512_loadu_ps(p); }
  static void store(float* p, Reg v) { _mm512_storeu_ps(p, v); }
  static Reg broadcast(const float* p) { return _mm512_set1_ps(*p); }
  static Reg fma(Reg a, Reg b, Reg c) { return _mm512_fmadd_ps(a, b, c); }
  static Reg add(Reg a, Reg b) { return _mm512_add_ps(a, b); }
  static Reg sub(Reg a, Reg b) { return _mm512_sub_ps(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm512_mul_ps(a, b); }
  static Reg max(Reg a, Reg b) { return _mm512_max_ps(a, b); }
  static __mmask16 first(int count) { return static_cast<__mmask16>((1u << count) - 1u); }
  static Reg load_first(const float* p, int count) { return _mm512_maskz_loadu_ps(first(count), p); }
  static void store_first(float* p, Reg v, int count) { _mm512_mask_storeu_ps(p, first(count), v); }
  static float halving_sum16(const Reg* reg) {
    const __m256 s8 = _mm256_add_ps(_mm512_castps512_ps256(reg[0]), _mm512_extractf32x8_ps(reg[0], 1));
    const __m128 s4 = _mm_add_ps(_mm256_castps256_ps128(s8), _mm256_extractf128_ps(s8, 1));
    const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));
    return _mm_cvtss_f32(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)));
  }
  // The halving sums of 8 columns' lanes (acc[g]: column g) by transposing
  // while adding: each level adds lane l and l + width of every column, as
  // halving_sum16 does, two columns' halves in one register. (8, not 16: the
  // 16 column pointers of a wider group spill.)
  static void column_sums(const Reg* acc, float* totals) {
    Reg half[4], quarter[2];
    for (int p = 0; p < 4; ++p) {  // lane l + l+8: 128-bit quarters 0,1 of column 2p and 2,3 of 2p + 1
      half[p] = _mm512_add_ps(_mm512_shuffle_f32x4(acc[2 * p], acc[2 * p + 1], 0x44),
                              _mm512_shuffle_f32x4(acc[2 * p], acc[2 * p + 1], 0xEE));
    }
    for (int p = 0; p < 2; ++p) {  // l + l+4: quarter q of quarter[p] is column 4p + q
      quarter[p] = _mm512_add_ps(_mm512_shuffle_f32x4(half[2 * p], half[2 * p + 1], 0x88),
                                 _mm512_shuffle_f32x4(half[2 * p], half[2 * p + 1], 0xDD));
    }
    // l + l+2: quarter q holds columns q and 4 + q; then l + l+1.
    const Reg eighth = _mm512_add_ps(_mm512_shuffle_ps(quarter[0], quarter[1], 0x44),
                                     _mm512_shuffle_ps(quarter[0], quarter[1], 0xEE));
    const Reg sums = _mm512_add_ps(_mm512_shuffle_ps(eighth, eighth, 0x88), _mm512_shuffle_ps(eighth, eighth, 0xDD));
    // Lane 4q is column q, lane 4q + 1 column 4 + q.
    const __m512i order = _mm512_setr_epi32(0, 4, 8, 12, 1, 5, 9, 13, 0, 0, 0, 0, 0, 0, 0, 0);
    _mm256_storeu_ps(totals, _mm512_castps512_ps256(_mm512_permutexvar_ps(order, sums)));
  }
};
