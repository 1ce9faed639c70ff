// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralWalk.h"

#include <cstdlib>
#include <sstream>

#if defined(__GNUC__) && defined(__x86_64__)
#define HRC_WALK_VECTOR_SIDES 1
#include <immintrin.h>
#endif

namespace vtkHexahedralWalk
{
#if HRC_WALK_VECTOR_SIDES
namespace
{
// The vector version's lanes: edge 8 g + l in lane l of group g (3 groups
// of 8 lanes for the 18 edges; lanes past the last edge take edge 0's ends
// and are masked off), its ends for each split, and the bit of the
// topology that chooses the split (0 below edge 12, where both are alike).
struct VectorLanes
{
  int From[2][24];
  int To[2][24];
  int SplitBit[24];
};

constexpr VectorLanes MakeVectorLanes()
{
  VectorLanes lanes{};
  for (int lane = 0; lane < 24; ++lane)
  {
    const int e = lane < NumberOfEdges ? lane : 0;
    for (int s = 0; s < 2; ++s)
    {
      lanes.From[s][lane] = EdgeEnd(e, s, 0);
      lanes.To[s][lane] = EdgeEnd(e, s, 1);
    }
    lanes.SplitBit[lane] = e < 12 ? 0 : e - 12;
  }
  return lanes;
}
constexpr VectorLanes Lanes = MakeVectorLanes();
constexpr unsigned AllEdges = (1u << NumberOfEdges) - 1u;

// EdgeSide's sign where the side is exactly 0 (and the edge not collapsed),
// from the same planar positions.
int TieSign(const float* points, const int ids[8], const Line<float>& line, int a, int b)
{
  PointOffset<float> pa, pb;
  OffsetPoint(points + 3 * ids[a], line, pa);
  OffsetPoint(points + 3 * ids[b], line, pb);
  int sign;
  EdgeSide(ids[a], ids[b], pa, pb, sign);
  return sign;
}

#define HRC_AVX2 __attribute__((target("avx2")))

// A coordinate of the 8 points (by their packed indices times 3), less the line's anchor.
HRC_AVX2 inline __m256 AnchoredCoordinate(
  const float* points, __m256i index, const Line<float>& line, int axis)
{
  return _mm256_sub_ps(
    _mm256_i32gather_ps(points + axis, index, 4), _mm256_set1_ps(line.Anchor[axis]));
}

// Lanes 8 g to 8 g + 7 of a lane table.
HRC_AVX2 inline __m256i GroupLanes(const int* table, int g)
{
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table + 8 * g));
}

// Half h (lanes 4 h to 4 h + 3) of 8 floats, in double.
HRC_AVX2 inline __m256d HalfInDouble(__m256 v, int h)
{
  return _mm256_cvtps_pd(h == 0 ? _mm256_castps256_ps128(v) : _mm256_extractf128_ps(v, 1));
}
} // namespace

//------------------------------------------------------------------------------
// No FMA in the target: the float operations are OffsetPoint's, unfused (the
// module builds with -ffp-contract=off), so the positions are bit for bit
// the scalar's; the products of floats are exact in double, so each side is
// too, and its sign.
HRC_AVX2 void ComputeEdgeSidesVector(const float* points,
  const int ids[8], int topology, const Line<float>& line, EdgeSides<float>& sides)
{
  const __m256i id = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ids));
  const __m256i index = _mm256_add_epi32(_mm256_add_epi32(id, id), id);
  const __m256 ux = AnchoredCoordinate(points, index, line, line.Axes[0]);
  const __m256 uy = AnchoredCoordinate(points, index, line, line.Axes[1]);
  const __m256 z = AnchoredCoordinate(points, index, line, line.Axes[2]);
  _mm256_storeu_ps(sides.U[line.Axes[0]], ux);
  _mm256_storeu_ps(sides.U[line.Axes[1]], uy);
  _mm256_storeu_ps(sides.U[line.Axes[2]], z);
  const __m256 x = _mm256_sub_ps(ux, _mm256_mul_ps(_mm256_set1_ps(line.Shear[0]), z));
  const __m256 y = _mm256_sub_ps(uy, _mm256_mul_ps(_mm256_set1_ps(line.Shear[1]), z));
  const __m256i splits = _mm256_set1_epi32(topology);
  const __m256i one = _mm256_set1_epi32(1);
  unsigned positive = 0, zero = 0, collapsed = 0;
  for (int g = 0; g < 3; ++g)
  {
    const __m256i bit = GroupLanes(Lanes.SplitBit, g);
    const __m256i split =
      _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_srlv_epi32(splits, bit), one), one);
    const __m256i from =
      _mm256_blendv_epi8(GroupLanes(Lanes.From[0], g), GroupLanes(Lanes.From[1], g), split);
    const __m256i to =
      _mm256_blendv_epi8(GroupLanes(Lanes.To[0], g), GroupLanes(Lanes.To[1], g), split);
    const __m256i same = _mm256_cmpeq_epi32(
      _mm256_permutevar8x32_epi32(id, from), _mm256_permutevar8x32_epi32(id, to));
    collapsed |= static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(same))) << (8 * g);
    const __m256 xa = _mm256_permutevar8x32_ps(x, from), ya = _mm256_permutevar8x32_ps(y, from);
    const __m256 xb = _mm256_permutevar8x32_ps(x, to), yb = _mm256_permutevar8x32_ps(y, to);
    for (int h = 0; h < 2; ++h)
    {
      const __m256d side = _mm256_sub_pd(_mm256_mul_pd(HalfInDouble(xa, h), HalfInDouble(yb, h)),
        _mm256_mul_pd(HalfInDouble(ya, h), HalfInDouble(xb, h)));
      const int shift = 8 * g + 4 * h;
      positive |= static_cast<unsigned>(
                    _mm256_movemask_pd(_mm256_cmp_pd(side, _mm256_setzero_pd(), _CMP_GT_OQ)))
        << shift;
      zero |= static_cast<unsigned>(
                _mm256_movemask_pd(_mm256_cmp_pd(side, _mm256_setzero_pd(), _CMP_EQ_OQ)))
        << shift;
      _mm_storeu_ps(sides.Side + shift, _mm256_cvtpd_ps(side));
    }
  }
  // A side neither positive nor 0 is negative (or not a number, as in
  // EdgeSide); a collapsed edge has no sign; a side of exactly 0 takes
  // EdgeSide's tie-break.
  unsigned negative = ~(positive | zero) & ~collapsed & AllEdges;
  positive &= ~collapsed & AllEdges;
  for (unsigned ties = zero & ~collapsed & AllEdges; ties != 0; ties &= ties - 1)
  {
    const int e = __builtin_ctz(ties);
    const int s = (topology >> Lanes.SplitBit[e]) & 1;
    const int sign = TieSign(points, ids, line, EdgeEnd(e, s, 0), EdgeEnd(e, s, 1));
    positive |= static_cast<unsigned>(sign > 0) << e;
    negative |= static_cast<unsigned>(sign < 0) << e;
  }
  sides.Positive = positive;
  sides.Negative = negative;
}
#undef HRC_AVX2

//------------------------------------------------------------------------------
bool HasVectorEdgeSides()
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && !std::getenv("HEXRAYCAST_NO_VECTOR_WALK");
}
#else
//------------------------------------------------------------------------------
void ComputeEdgeSidesVector(
  const float* points, const int ids[8], int topology, const Line<float>& line, EdgeSides<float>& sides)
{
  ComputeEdgeSides(points, ids, topology, line, sides);
}

//------------------------------------------------------------------------------
bool HasVectorEdgeSides()
{
  return false;
}
#endif

//------------------------------------------------------------------------------
std::string TablesGLSL()
{
  std::ostringstream out;
  out << "#define HRC_NUMBER_OF_EDGES " << NumberOfEdges << "\n";
  out << "#define HRC_INVERTED_BIT " << vtkHexahedralMesh::InvertedBit << "\n";
  out << "#define HRC_STALL_LIMIT " << StallLimit << "\n";
  // hrcCellCrossing's edges and triangles, written out with constant indices.
  out << "#define HRC_CELL_SIDES \\\n";
  const auto edge = [&](int e, int a, int b) {
    out << "  side[" << e << "] = hrcEdgeSide(ids[" << a << "], ids[" << b << "], offsets[" << a
        << "], offsets[" << b << "], sign[" << e << "]);";
  };
  for (int e = 0; e < 12; ++e)
  {
    edge(e, HexEdges[e][0], HexEdges[e][1]);
    out << " \\\n";
  }
  for (int f = 0; f < 6; ++f)
  {
    out << "  if (((topology >> " << f << ") & 1) == 0) {";
    edge(12 + f, EdgeEnd(12 + f, 0, 0), EdgeEnd(12 + f, 0, 1));
    out << " } else {";
    edge(12 + f, EdgeEnd(12 + f, 1, 0), EdgeEnd(12 + f, 1, 1));
    out << " } \\\n";
  }
  for (int e = 0; e < NumberOfEdges; ++e)
  {
    out << "  positive |= uint(sign[" << e << "] > 0) << " << e << "; negative |= uint(sign[" << e
        << "] < 0) << " << e << ";" << (e + 1 < NumberOfEdges ? " \\" : "") << "\n";
  }
  // The packed point indices of triangle k of face f, for the GPU walk's
  // look for a re-entry through a folded boundary face.
  out << "ivec3 hrcFaceTriangle(int ids[8], int topology, int f, int k)\n{\n";
  for (int f = 0; f < 6; ++f)
  {
    for (int s = 0; s < 2; ++s)
    {
      for (int k = 0; k < 2; ++k)
      {
        const int* v = Triangles.Vertex[f][s][k];
        out << "  if (f == " << f << " && ((topology >> " << f << ") & 1) == " << s << " && k == " << k
            << ") return ivec3(ids[" << v[0] << "], ids[" << v[1] << "], ids[" << v[2] << "]);\n";
      }
    }
  }
  out << "  return ivec3(-1);\n}\n";
  out << "#define HRC_CELL_TRIANGLES \\\n";
  for (int f = 0; f < 6; ++f)
  {
    for (int s = 0; s < 2; ++s)
    {
      out << (s == 0 ? "  if (((topology >> " + std::to_string(f) + ") & 1) == 0) { \\\n"
                     : "  } else { \\\n");
      for (int k = 0; k < 2; ++k)
      {
        const int* e = Triangles.Edge[f][s][k];
        const int* sense = Triangles.Sense[f][s][k];
        const int* v = Triangles.Vertex[f][s][k];
        out << "    hrcConsiderTriangle(" << f << ", " << k << ", " << Masks.Forward[f][s][k] << "u, "
            << Masks.Backward[f][s][k] << "u";
        for (int j = 0; j < 3; ++j)
        {
          out << ", hrc_real(" << sense[j] << ") * side[" << e[j] << "]";
        }
        out << ", offsets[" << v[0] << "], offsets[" << v[1] << "], offsets[" << v[2]
            << "], withWanted, withOther, wanted, leaving, tFrom, ahead, line, nearMissPass, best, "
               "other, nearMissGap); \\\n";
      }
    }
    out << "  }" << (f < 5 ? " \\" : "") << "\n";
  }
  return out.str();
}
} // namespace vtkHexahedralWalk
