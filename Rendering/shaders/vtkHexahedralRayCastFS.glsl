//VTK::System::Dec
//VTK::HexRayCast::Extensions
// SPDX-License-Identifier: BSD-3-Clause
//
// One fragment per boundary triangle that faces the camera. Compiled twice:
// with HRC_ENTRY_PASS it only keeps the entries behind the pixel's previous
// exit and in front of the scene (the depth test then keeps the nearest);
// without, it walks that ray from cell to cell and integrates it. Variants:
// HRC_ISOSURFACES (iso-surfaces), HRC_SURFACES_ONLY (no emission),
// HRC_CAPTURE_SURFACES (first surface crossing to outputs 2 and 3),
// HRC_SKIP_INVISIBLE (cells whose field range is invisible and holds no iso
// value are crossed without integrating), HRC_GLOBAL_FRAME (the coefficients'
// frame), HRC_CELL_DATA (with HRC_ISOSURFACES: a field constant in each
// cell, whose surfaces lie on the faces between cells), HRC_SMOOTH_NORMALS
// (with HRC_ISOSURFACES: surfaces lit with the interpolated point
// gradients), HRC_PROJECTION (1: maximum, -1: minimum intensity projection
// instead of the integral; each pass carries the extreme so far in output
// 2), HRC_ISOPARAMETRIC (the flagged cells take VTK's interpolation:
// vtkHexahedralIsoparametric.glsl), HRC_LOOP_BUDGET (software rasterizers:
// rays stop at a count of loop iterations, below). The mesh is read only
// through vtkHexahedralMeshBuffers.glsl.
//VTK::Output::Dec

//VTK::HexRayCast::Dec

// Every loop iteration is counted where the shader keeps the OpenGL
// implementation's loop budget (HRC_LOOP_BUDGET, on llvmpipe: it ends the
// loops of an invocation after 65,535 of their iterations together,
// silently). There a pass also walks at most HRC_PASS_CELLS cells of a ray.
// A ray that reaches either as it comes to a cell, or reaches the budget
// inside one (the isoparametric field's loops; the cell's part is dropped),
// goes on from that cell in the next pass (hrcStopForNextPass). A pass's
// first cell may count to 4 times the budget; a ray that reaches that stops
// and is reported as truncated, as at the step bound. The shared kernels
// tick at HRC_LOOP_TICK.
#ifdef HRC_LOOP_BUDGET
int hrcLoopCount = 0;
bool hrcLoopBudgetInsideCell = false; // a cell's own loop reached it
// What a cell's own loops may reach: more for a pass's first cell, which
// cannot go on in a later pass (it would start there again).
int hrcCellLoopBudget = HRC_LOOP_BUDGET;
#define HRC_LOOP_TICK ++hrcLoopCount;
#else
#define HRC_LOOP_TICK
#endif

// How far exits are pushed back in the entry depth (a share of the ray's
// length) in the first pass: beyond the float rounding of an entry's depth.
#define HRC_EXIT_DEPTH_BIAS 2.0e-7

// Real-valued buffers hold vec4s (single precision) or dvec4s packed as two
// uvec4 texels (double precision): hrcFetch reads the i-th vec4 either way.
uniform HRC_REAL_SAMPLER nodeScalars; // transfer-function nodes, sorted (vec4: 4 nodes)
uniform HRC_REAL_SAMPLER nodeOptics;  // their colour and extinction
uniform int nodeCount;
uniform sampler2D sceneDepth;
uniform sampler2D previousExits;
#ifndef HRC_ENTRY_PASS
uniform sampler2D entryTriangles; // the entry pass's kept boundary triangle: hrcEntryTriangle
in vec2 texCoord;                 // vtkOpenGLQuadHelper's, at this pixel's centre
#endif
uniform int firstPass;
uniform hrc_mat4 DCMCMatrix; // clip to shifted data coordinates
// The pixel rays, affine in the pixel's (x, y) in NDC: their near-plane
// points nearPoint[0] + x nearPoint[1] + y nearPoint[2], and their spans to
// the far plane likewise (computed in double on the CPU: unprojecting the
// far plane in float cancels catastrophically when near / far is small).
uniform hrc_vec3 nearPoint[3];
uniform hrc_vec3 farSpan[3];
uniform hrc_mat4 MCWCMatrix; // shifted data to world coordinates
uniform vec2 viewportSize;
uniform float stopOpacity;
uniform int maximumSteps;
#ifdef HRC_PROJECTION
uniform sampler2D previousProjection; // the extreme of the passes before: value, t (two floats), hit
uniform float unitDistance;           // the scalar opacity unit distance
#endif

int hrcNodeCount()
{
  return nodeCount;
}

hrc_real hrcNodeScalar(int i)
{
  return hrcFetch(nodeScalars, i / 4)[i % 4];
}

hrc_vec3 hrcNodeColor(int i)
{
  return hrcFetch(nodeOptics, i).rgb;
}

hrc_real hrcNodeExtinction(int i)
{
  return hrcFetch(nodeOptics, i).a;
}

#ifdef HRC_ISOSURFACES
// HRC_MAX_LIGHTS: vtkHexahedralRayIntegration::MaximumShaderLights
// (SharedConstantsGLSL).
uniform HRC_REAL_SAMPLER isoValues; // sorted (vec4: 4 values)
uniform samplerBuffer isoOptics;    // colour and opacity of each
uniform int isoCount;
uniform mat3 normalMatrix;          // data to world, for gradients
uniform int shade;
uniform vec4 material;              // ambient, diffuse, specular, specular power
uniform int lightCount;
uniform vec4 lightPosition[HRC_MAX_LIGHTS]; // w = 1: positional
uniform vec3 lightDirection[HRC_MAX_LIGHTS]; // towards the light, or the cone's axis
uniform vec3 lightDiffuse[HRC_MAX_LIGHTS];
uniform vec3 lightSpecular[HRC_MAX_LIGHTS];
uniform vec3 lightAttenuation[HRC_MAX_LIGHTS];
uniform vec2 lightCone[HRC_MAX_LIGHTS]; // cosine of the angle (-1: none), exponent

int hrcIsoCount()
{
  return isoCount;
}

hrc_real hrcIsoValue(int i)
{
  return hrcFetch(isoValues, i / 4)[i % 4];
}

#endif

//VTK::HexRayCast::Kernels

//VTK::HexRayCast::Walk

#ifdef HRC_ISOPARAMETRIC
uniform float fieldTolerance; // the isoparametric pieces' tolerance, scalar units
uniform float isoSettledStep; // vtkHexahedralIsoparametric::SettledStep of it
//VTK::HexRayCast::Isoparametric
// Whether the cell being integrated takes VTK's interpolation (hrcIsoThis),
// for its surfaces' normals.
bool hrcCellIsIsoparametric = false;
#endif

#ifdef HRC_ISOSURFACES
// The cell being integrated, for the surfaces crossed in it.
hrc_vec4 hrcCellK0, hrcCellK1;        // its coefficients
hrc_vec3 hrcCellRows[3];              // its frame: q = rows * (x - origin)
hrc_vec3 hrcCellQ0, hrcCellDq;        // the segment's start and direction in it
int hrcCellIds[8];                    // its points
hrc_real hrcCellT0;                   // the segment's start on the ray
hrc_vec3 hrcRayOrigin, hrcRayDirection;
// The ray's first surface crossing.
hrc_real hrcFirstSurfaceT = -1.0;
vec3 hrcFirstSurfaceNormal = vec3(0.0);
#ifdef HRC_CELL_DATA
// The normal of the triangle the current cell was entered through, turned
// the way the field jumps there (the C++ walk's entryNormal): a constant
// field's surfaces lie on that face.
hrc_vec3 hrcEntryNormal = hrc_vec3(0.0);
#endif

// Blinn-Phong, as vtkHexahedralRayIntegration::ShadeSurface.
vec3 hrcShadeSurface(vec3 color, vec3 normal, vec3 toEye, vec3 position)
{
  if (shade == 0)
  {
    return color;
  }
  vec3 diffuse = vec3(0.0), specular = vec3(0.0);
  for (int i = 0; i < lightCount && i < HRC_MAX_LIGHTS; ++i)
  {
    HRC_LOOP_TICK
    vec3 toLight = lightDirection[i];
    float strength = 1.0;
    if (lightPosition[i].w != 0.0)
    {
      vec3 offset = lightPosition[i].xyz - position;
      float distance = length(offset);
      toLight = distance > 0.0 ? offset / distance : normal;
      vec3 a = lightAttenuation[i];
      strength /= max(a.x + distance * (a.y + distance * a.z), 1.0e-30);
      if (lightCone[i].x > -1.0)
      {
        float axis = -dot(toLight, lightDirection[i]);
        strength *= axis < lightCone[i].x ? 0.0 : pow(max(axis, 0.0), lightCone[i].y);
      }
    }
    float lambert = max(dot(normal, toLight), 0.0);
    vec3 sum = toLight + toEye;
    vec3 halfway = length(sum) > 0.0 ? normalize(sum) : normal;
    float highlight = lambert > 0.0 ? pow(max(dot(normal, halfway), 0.0), material.w) : 0.0;
    diffuse += strength * lambert * lightDiffuse[i];
    specular += strength * highlight * lightSpecular[i];
  }
  return material.x * color + material.y * diffuse * color + material.z * specular;
}

// Composites surface `iso` where the segment of the current cell crosses it.
void hrcSurfaceHit(int iso, hrc_real s, inout hrcRayAccumulator acc)
{
#ifdef HRC_CELL_DATA
  hrc_vec3 gData = hrcEntryNormal;
#elif defined(HRC_SMOOTH_NORMALS)
  // The point gradients interpolated at the hit (the C++ walk's SmoothGradient).
  hrc_real w[8];
  hrcSmoothWeights(hrcCellQ0 + s * hrcCellDq, w);
  hrc_vec3 gData = hrc_vec3(0.0);
  for (int v = 0; v < 8; ++v)
  {
    gData += w[v] * hrc_vec3(hrcPointGradient(hrcCellIds[v]));
  }
#else
  hrc_vec3 gData;
#ifdef HRC_ISOPARAMETRIC
  if (hrcCellIsIsoparametric)
  {
    hrc_vec3 u = hrc_vec3(0.5);
    hrcIsoInvert(hrcIsoThis, hrcRayOrigin + (hrcCellT0 + s) * hrcRayDirection, u);
    gData = hrcIsoGradient(hrcIsoThis, u);
  }
  else
#endif
  {
    hrc_vec3 gq = hrcTrilinearGradient(hrcCellK0, hrcCellK1, hrcCellQ0 + s * hrcCellDq);
    gData = hrcCellRows[0] * gq.x + hrcCellRows[1] * gq.y + hrcCellRows[2] * gq.z;
  }
#endif
  vec3 g = normalMatrix * vec3(gData);
  vec3 direction = normalize(vec3(hrc_mat3(MCWCMatrix) * hrcRayDirection));
  vec3 normal = length(g) > 0.0 ? normalize(g) : -direction;
  hrc_real t = hrcCellT0 + s;
  if (hrcFirstSurfaceT < 0.0)
  {
    hrcFirstSurfaceT = t;
    hrcFirstSurfaceNormal = normal;
  }
  vec3 facing = dot(normal, direction) > 0.0 ? -normal : normal;
  vec3 position = vec3((MCWCMatrix * hrc_vec4(hrcRayOrigin + t * hrcRayDirection, 1.0)).xyz);
  vec4 optics = texelFetch(isoOptics, iso);
  vec3 color = hrcShadeSurface(optics.rgb, facing, -direction, position);
  hrcAccumulateSurface(acc, hrc_vec3(optics.a * color), hrc_real(optics.a));
}
#endif

// The pixel's ray from the near plane, parameterised by world distance.
struct hrcRay
{
  hrc_vec3 Origin;    // shifted data coordinates
  hrc_vec3 Direction; // data units per world unit
  hrc_real Length;    // to the far plane
};

hrc_vec3 hrcUnproject(hrc_vec2 ndc, hrc_real z)
{
  hrc_vec4 p = DCMCMatrix * hrc_vec4(ndc, z, 1.0);
  return p.xyz / p.w;
}

hrcRay hrcPixelRay(hrc_vec2 ndc)
{
  hrc_vec3 origin = nearPoint[0] + ndc.x * nearPoint[1] + ndc.y * nearPoint[2];
  hrc_vec3 span = farSpan[0] + ndc.x * farSpan[1] + ndc.y * farSpan[2];
  hrc_real spanLength = length(hrc_mat3(MCWCMatrix) * span);
  hrcRay ray;
  ray.Origin = origin;
  ray.Direction = span / spanLength;
  ray.Length = spanLength;
  return ray;
}

// Where the ray meets the opaque scene (window depth in [0, 1]).
hrc_real hrcSceneT(hrcRay ray, hrc_vec2 ndc, float depth)
{
  if (depth >= 1.0)
  {
    return ray.Length;
  }
  hrc_vec3 p = hrcUnproject(ndc, 2.0 * hrc_real(depth) - 1.0);
  return length(hrc_mat3(MCWCMatrix) * (p - ray.Origin));
}

// Where a walk left the mesh, for the next pass's entry pass: the line's t
// there (from its anchor, the same for every pass of the pixel) as the sum
// of three floats, exact in both precisions, and the cell it left (a float:
// exact below 2^24 cells, which only the rule at equal t below reads). The
// next entry is then the one the C++ walk takes (vtkHexahedralReferenceMapper):
// after the exit, or at it into another cell (-1: none). A ray that reached
// the step bound has HRC_TRUNCATED_EXIT instead (cell -2), one that is done
// 3e38 everywhere (no entry comes after it).
#define HRC_TRUNCATED_EXIT vec4(0.0, 0.0, 0.0, -2.0)
vec4 hrcExitRecord(hrc_real lineT, int cell)
{
  float high = float(lineT);
  hrc_real rest = lineT - hrc_real(high);
  float middle = float(rest);
  return vec4(high, middle, float(rest - hrc_real(middle)), float(cell));
}

// A ray that this pass stopped at a cell for the loop budget goes on from
// there in the next pass: its record holds the line's t at the cell's entry
// and -3 - the cell, exact below 2^24 cells (above, the ray stops as
// truncated). The next entry pass keeps it with the depth 0 and the entry
// record HRC_RESUME_ENTRY.
#define HRC_RESUMABLE_CELLS 16777213
#define HRC_RESUME_ENTRY vec4(-2.0, 0.0, 0.0, 0.0) // r: -2 (a triangle's: >= 0, none: -1)
vec4 hrcResumeRecord(hrc_real lineT, int cell)
{
  vec4 record = hrcExitRecord(lineT, cell);
  record.a = -3.0 - float(cell);
  return record;
}

bool hrcResumes(vec4 record)
{
  return record.a <= -3.0;
}

int hrcResumeCell(vec4 record)
{
  return int(-3.0 - record.a);
}

// (An entry at the exit's t counts only through a triangle the line
// crosses, as the C++ walk's entries are: rasterisation also covers pixels
// whose line misses the triangle by a fraction of a pixel.)
bool hrcEntersAfter(hrc_real lineT, int cell, bool crossed, vec4 exit)
{
  hrc_real exitT = (hrc_real(exit.r) + hrc_real(exit.g)) + hrc_real(exit.b);
  return lineT > exitT || (crossed && lineT == exitT && float(cell) != exit.a);
}

// The cell that holds the line's point tStart, walking backwards from
// `cell`, which the line leaves at tLeave; -1 if that walk leaves the mesh
// first (the C++ walk's LocateBackwards).
int hrcLocateBackwards(int cell, hrcLine line, hrc_real tStart, hrc_real tLeave)
{
  int stalled = 0; // zero-length steps back in a row
  for (int step = 0; step < maximumSteps && cell >= 0; ++step)
  {
    HRC_LOOP_TICK
    int ids[8], topology;
    hrcCellTopology(cell, ids, topology);
    hrcCrossing entry = hrcCellCrossing(ids, topology, line, false, tLeave, false);
    stalled = entry.T < tLeave ? 0 : stalled + 1;
    if (entry.Face < 0 || entry.T <= tStart || stalled > HRC_STALL_LIMIT)
    {
      return cell;
    }
    tLeave = entry.T;
    cell = hrcCellNeighbor(cell, entry.Face);
  }
  return -1;
}

// The field along the ray in `cell` (points `ids`) from t0 on, as a cubic in
// t - t0 (and, with iso-surfaces, the cell's frame for their normals).
hrc_vec4 hrcCellCubic(int cell, int ids[8], hrcRay ray, hrc_real t0)
{
  hrc_vec3 origin, rows[3];
  hrcCellFrame(ids, origin, rows);
  hrc_vec4 k0, k1;
  hrcCellCoefficients(cell, k0, k1);
  hrc_vec3 x = ray.Origin + t0 * ray.Direction - origin;
  hrc_vec3 q0 = hrc_vec3(dot(rows[0], x), dot(rows[1], x), dot(rows[2], x));
  hrc_vec3 dq = hrc_vec3(dot(rows[0], ray.Direction), dot(rows[1], ray.Direction),
    dot(rows[2], ray.Direction));
  hrc_vec4 f = hrcRayCubic(k0, k1, q0, dq);
#ifdef HRC_ISOSURFACES
  hrcCellK0 = k0;
  hrcCellK1 = k1;
  hrcCellIds = ids;
  hrcCellRows = rows;
  hrcCellQ0 = q0;
  hrcCellDq = dq;
  hrcCellT0 = t0;
  hrcRayOrigin = ray.Origin;
  hrcRayDirection = ray.Direction;
#endif
  return f;
}

#ifdef HRC_CELL_DATA
// The normal (not of unit length) of triangle k of the cell's face f, its
// vertices in the walk's order (the C++ walk's FaceNormal).
hrc_vec3 hrcFaceNormal(int ids[8], int topology, int f, int k)
{
  ivec3 t = hrcFaceTriangle(ids, topology, f, k);
  hrc_vec3 p0 = hrcMeshPoint(t.x);
  return cross(hrcMeshPoint(t.y) - p0, hrcMeshPoint(t.z) - p0);
}
#endif

#ifdef HRC_PROJECTION
// The ray's extreme so far and where it is (-1: none), from the passes
// before this one on.
hrc_real hrcProjectedValue = 0.0;
hrc_real hrcProjectedT = -1.0;

// The extreme of the field f (a cubic in t - t0) over [t0, t1], kept if it
// is the ray's so far (the first of equal values).
void hrcKeepExtreme(hrc_vec4 f, hrc_real t0, hrc_real t1)
{
  hrc_vec2 e = hrcCubicExtreme(f, t1 - t0, HRC_PROJECTION > 0);
  bool further = HRC_PROJECTION > 0 ? e.x > hrcProjectedValue : e.x < hrcProjectedValue;
  if (hrcProjectedT < 0.0 || further)
  {
    hrcProjectedValue = e.x;
    hrcProjectedT = t0 + e.y;
  }
}

// The projection's outputs: its colour (output 0, not blended: it replaces
// the passes' before) and the extreme so far with its t in two floats (output 2).
void hrcWriteProjection()
{
  float hit = hrcProjectedT >= 0.0 ? 1.0 : 0.0;
  gl_FragData[0] = hit > 0.0 ? vec4(hrcProjectedColor(hrcProjectedValue, hrc_real(unitDistance))) : vec4(0.0);
  float tHigh = float(hrcProjectedT);
  gl_FragData[2] = vec4(float(hrcProjectedValue), tHigh, float(hrcProjectedT - hrc_real(tHigh)), hit);
}
#endif

#ifdef HRC_ISOPARAMETRIC
// The isoparametric segment whose pieces are taken: its cell's points, the
// ray, and (integrating) the ray's accumulator and surface track.
int hrcPieceIds[8];
hrcRay hrcPieceRay;
hrcRayAccumulator hrcPieceAcc;
hrcIsoTrack hrcPieceTrack;

// Takes one piece of an isoparametric cell's segment (the C++ walk's
// IntegrateCell and ProjectCell, piece by piece): its extreme, or its
// integral with the cell's frame at the piece's start for its surfaces.
bool hrcIsoparametricPiece(hrc_real t0, hrc_real t1, hrc_vec4 f)
{
#ifdef HRC_PROJECTION
  hrcKeepExtreme(f, t0, t1);
  return true;
#else
  hrcCellCubic(hrcIsoCellId, hrcPieceIds, hrcPieceRay, t0);
  hrcIntegrateSegment(f, t1 - t0, hrc_real(stopOpacity), hrcPieceAcc, hrcPieceTrack);
  return hrcPieceAcc.Opacity < stopOpacity;
#endif
}
#endif

#ifdef HRC_PROJECTION
// The extreme of the field over the cell's segment, kept if it is the ray's
// so far: the C++ walk's ProjectCell.
void hrcProjectCell(int cell, int ids[8], hrcRay ray, hrc_real t0, hrc_real t1)
{
#ifdef HRC_ISOPARAMETRIC
  if (hrcCellIsoparametric(cell))
  {
    hrcPieceIds = ids;
    hrcPieceRay = ray;
    hrcIsoparametricPieces(cell, ray.Origin, ray.Direction, t0, t1, hrc_real(fieldTolerance),
      hrc_real(isoSettledStep));
    return;
  }
#endif
  hrcKeepExtreme(hrcCellCubic(cell, ids, ray, t0), t0, t1);
}
#endif

void hrcIntegrateCell(int cell, int ids[8], hrcRay ray, hrc_real t0, hrc_real t1,
  inout hrcRayAccumulator acc, inout hrcIsoTrack track)
{
#ifdef HRC_ISOPARAMETRIC
  if (hrcCellIsoparametric(cell))
  {
    hrcPieceIds = ids;
    hrcPieceRay = ray;
    hrcPieceAcc = acc;
    hrcPieceTrack = track;
    hrcCellIsIsoparametric = true;
    hrcIsoparametricPieces(cell, ray.Origin, ray.Direction, t0, t1, hrc_real(fieldTolerance),
      hrc_real(isoSettledStep));
    hrcCellIsIsoparametric = false;
#ifdef HRC_LOOP_BUDGET
    if (hrcLoopBudgetInsideCell)
    {
      return; // cut short: nothing of the cell is kept (hrcWalkCells goes on from it later)
    }
#endif
    acc = hrcPieceAcc;
    track = hrcPieceTrack;
    return;
  }
#endif
  hrc_vec4 f = hrcCellCubic(cell, ids, ray, t0);
#ifdef HRC_CELL_DATA
  hrc_real jump = f.x - track.Value; // at the entry face, where the track is known
  hrcEntryNormal = dot(hrcEntryNormal, ray.Direction) * jump < 0.0 ? -hrcEntryNormal : hrcEntryNormal;
#endif
  hrcIntegrateSegment(f, t1 - t0, hrc_real(stopOpacity), acc, track);
}

#ifdef HRC_SKIP_INVISIBLE
// Crosses a cell whose field range is invisible without integrating it (the
// C++ walk's PassInvisibleCell): always without iso-surfaces; with them,
// unless the field jumps over one at its entry face, the track carried through.
bool hrcPassInvisibleCell(int cell, int ids[8], hrcRay ray, hrc_real t0, hrc_real t1,
  inout hrcIsoTrack track)
{
  if (!hrcCellInvisible(cell))
  {
    return false;
  }
#ifdef HRC_ISOSURFACES
#ifdef HRC_ISOPARAMETRIC
  if (hrcCellIsoparametric(cell))
  {
    return false; // integrated: its pieces carry the track
  }
#endif
  return hrcPassSegment(hrcCellCubic(cell, ids, ray, t0), t1 - t0, track);
#else
  return true;
#endif
}
#endif

#ifndef HRC_ENTRY_PASS
void hrcResetTrack(inout hrcIsoTrack track)
{
  track.Value = 0.0;
  track.Band = -1.0;
  track.Surface = -1;
  track.Near = false;
}

// A ray's walk through the mesh in one pass, from main's entry on.
struct hrcWalk
{
  int Cell;
  hrc_real T; // on the line, from its anchor
  int Step;
  int Stalled; // zero-length steps in a row
  hrcRayAccumulator Acc;
  hrcIsoTrack Track;
  vec4 ExitRecord;
};

#ifdef HRC_LOOP_BUDGET
// Ends this pass's walk at w.Cell, of which nothing is kept: the next pass
// goes on from there where it can (else the ray stops, truncated).
bool hrcStopForNextPass(inout hrcWalk w, bool canGoOn)
{
  if (canGoOn && w.Cell < HRC_RESUMABLE_CELLS)
  {
    w.ExitRecord = hrcResumeRecord(w.T, w.Cell);
  }
  return false;
}
#endif

// Walks from w.Cell, entered at w.T, integrating each cell, until the ray
// is done (opaque, at the scene's depth, at the step bound, or with no
// way out of a cell: false, w.ExitRecord says which) or leaves the mesh
// through triangle leftTriangle of w.Cell's boundary face leftFace (true).
bool hrcWalkCells(inout hrcWalk w, hrcRay ray, hrcLine line, hrc_real anchorT, hrc_real tScene,
  out int leftFace, out int leftTriangle)
{
  leftFace = 0;
  leftTriangle = 0;
  int ids[8], topology;
  for (; w.Step < maximumSteps; ++w.Step)
  {
    HRC_LOOP_TICK
#ifdef HRC_LOOP_BUDGET
    if (hrcLoopCount > HRC_LOOP_BUDGET || w.Step >= HRC_PASS_CELLS)
    {
      return hrcStopForNextPass(w, true); // nothing of w.Cell is integrated yet
    }
    hrcCellLoopBudget = w.Step == 0 ? 4 * HRC_LOOP_BUDGET : HRC_LOOP_BUDGET;
#endif
    hrcCellTopology(w.Cell, ids, topology);
    hrcCrossing exit = hrcExitCrossing(ids, topology, line, w.T, w.Stalled);
    if (exit.Face < 0)
    {
      w.ExitRecord = hrcExitRecord(w.T, w.Cell); // no way out within rounding: leave the mesh here
      return false;
    }
    hrc_real t0 = anchorT + w.T, tExit = anchorT + exit.T;
    hrc_real tEnd = min(tExit, tScene);
#ifdef HRC_PROJECTION
    if (tEnd > t0)
    {
      hrcProjectCell(w.Cell, ids, ray, t0, tEnd);
    }
#else
#ifdef HRC_SKIP_INVISIBLE
    if (tEnd > t0 && !hrcPassInvisibleCell(w.Cell, ids, ray, t0, tEnd, w.Track))
#else
    if (tEnd > t0)
#endif
    {
      hrcIntegrateCell(w.Cell, ids, ray, t0, tEnd, w.Acc, w.Track);
    }
#endif
#ifdef HRC_LOOP_BUDGET
    if (hrcLoopBudgetInsideCell)
    {
      // The cell's own loops reached the budget and its part was dropped:
      // the next pass integrates it again from its entry, unless it was
      // this pass's first cell, which would reach the budget again. A
      // projection's extreme is only the larger for a part taken twice.
      return hrcStopForNextPass(w, w.Step > 0);
    }
#endif
    if (w.Acc.Opacity >= stopOpacity || tExit >= tScene)
    {
      w.ExitRecord = vec4(3.0e38); // done: nothing behind counts
      return false;
    }
    int next = hrcCellNeighbor(w.Cell, exit.Face);
#ifdef HRC_CELL_DATA
    hrcEntryNormal = hrcFaceNormal(ids, topology, exit.Face, exit.Triangle);
#endif
    w.T = exit.T;
    if (next < 0)
    {
      leftFace = exit.Face;
      leftTriangle = exit.Triangle;
      return true;
    }
    w.Cell = next;
  }
  return false;
}

// Whether the line, having left `cell` at t through triangle `triangle` of
// its boundary face `face`, enters it again at once through the face's
// other triangle, and where (tBack). Through a boundary face folded along
// its diagonal, seen edge-on, rasterisation misses that entry where its
// sliver is thinner than the sub-pixel grid, so the walk looks for it here
// (the C++ walk's boundary search finds the same triangle). Outside the
// walk's loop, which stays as small.
bool hrcReentersFoldedFace(int cell, int face, int triangle, hrcLine line, hrc_real t,
  out hrc_real tBack)
{
  int ids[8], topology;
  hrcCellTopology(cell, ids, topology);
  ivec3 other = hrcFaceTriangle(ids, topology, face, 1 - triangle);
  hrcPointOffset a = hrcOffsetPoint(hrcMeshPoint(other.x), line);
  hrcPointOffset b = hrcOffsetPoint(hrcMeshPoint(other.y), line);
  hrcPointOffset c = hrcOffsetPoint(hrcMeshPoint(other.z), line);
  int sa, sb, sc;
  hrc_real ab = hrcEdgeSide(other.x, other.y, a, b, sa);
  hrc_real bc = hrcEdgeSide(other.y, other.z, b, c, sb);
  hrc_real ca = hrcEdgeSide(other.z, other.x, c, a, sc);
  // Entering, strictly inside: on its edges (a ray through the diagonal
  // of a flat face) the ties give both triangles the crossing, one
  // leaving and one entering, at one point.
  hrc_real entering = ((topology >> HRC_INVERTED_BIT) & 1) != 0 ? 1.0 : -1.0;
  tBack = hrcCrossingT(a, b, c, ab, bc, ca, line);
  return entering * ab > 0.0 && entering * bc > 0.0 && entering * ca > 0.0 && tBack > t;
}

// The walk pass's outputs: the ray's colour and opacity, its exit record,
// its projection, and its first iso-surface crossing.
void hrcWriteRay(hrcRayAccumulator acc, vec4 exitRecord)
{
  gl_FragData[0] = vec4(vec3(acc.Color), float(acc.Opacity));
  gl_FragData[1] = exitRecord;
#ifdef HRC_PROJECTION
  hrcWriteProjection();
#endif
#ifdef HRC_CAPTURE_SURFACES
  // Blended front to back like the colour: a pass keeps an earlier pass's
  // crossing and adds its own only where there was none.
  float hit = hrcFirstSurfaceT >= 0.0 ? 1.0 : 0.0;
  gl_FragData[2] = vec4(hit * hrcFirstSurfaceNormal, hit);
  // t as the sum of two floats, to keep the double precision variant's.
  float tHigh = float(hrcFirstSurfaceT);
  float tLow = float(hrcFirstSurfaceT - hrc_real(tHigh));
  gl_FragData[3] = vec4(hit * tHigh, hit * tLow, 0.0, hit);
#endif
}
#endif

// The entry pass keeps, in each pixel its depth test kept a fragment of, the
// boundary triangle's index, in two floats of 16 bits each (exact);
// entryTriangles is cleared to -1 where none.
vec4 hrcEntryTriangleRecord(int triangle)
{
  return vec4(float(triangle & 0xffff), float(triangle >> 16), 0.0, 0.0);
}

int hrcEntryTriangle(vec4 record)
{
  return record.r < 0.0 ? -1 : int(record.r) + (int(record.g) << 16);
}

// The entry pass draws the boundary triangles; the integration pass covers
// the targets, so that a block of pixels shaded together walks together
// whatever triangles its rays entered through.
void main()
{
  ivec2 pixel = ivec2(gl_FragCoord.xy);
#ifdef HRC_ENTRY_PASS
  int triangle = gl_PrimitiveID;
  // After the first pass only a ray that left the mesh can enter again: one
  // that is done (3e38: it had no entry, or it ended inside) or truncated
  // is passed over before its crossing is computed (the test below would
  // discard it too).
  vec4 previous = texelFetch(previousExits, pixel, 0);
  if (firstPass == 0 && hrcResumes(previous))
  {
    gl_FragDepth = 0.0; // before any entry: the ray goes on from its cell
    gl_FragData[0] = HRC_RESUME_ENTRY;
    return;
  }
  if (firstPass == 0 && (previous.a == -2.0 || previous.r >= 1.0e38))
  {
    discard;
  }
#else
  vec4 entryRecord = texture(entryTriangles, texCoord); // nearest: this pixel's
  bool resuming = entryRecord.r == HRC_RESUME_ENTRY.r;
  int triangle = resuming ? 0 : hrcEntryTriangle(entryRecord);
  if (triangle < 0)
  {
    discard; // no entry this pass (the depth test has passed over these pixels)
  }
#endif
  hrc_vec2 ndc = hrc_vec2(gl_FragCoord.xy) / hrc_vec2(viewportSize) * 2.0 - 1.0;
  hrcRay ray = hrcPixelRay(ndc);
  hrc_real anchorT;
  hrcLine line = hrcMakeLine(ray.Origin, ray.Direction, anchorT);
  // The boundary triangle rasterised here, and where the line meets it
  // (the line may miss it by a fraction of a pixel: rasterisation decides
  // coverage on a sub-pixel grid).
  ivec4 corner = hrcBoundaryTriangle(triangle);
  int cell = corner.w;
  int ids[8], topology;
  hrcCellTopology(cell, ids, topology);
  hrc_real tLine;
  int way;
  bool crossed = hrcTriangleCrossing(hrcMeshPoint(corner.x), hrcMeshPoint(corner.y),
                   hrcMeshPoint(corner.z), corner.xyz, line, tLine, way) != 0;
  int outward = ((topology >> HRC_INVERTED_BIT) & 1) != 0 ? -1 : 1;
  // A triangle the ray leaves through counts only in the first pass, where
  // it is the first crossing of a ray that starts inside the mesh.
  bool startsInside = way != -outward;
#ifndef HRC_ENTRY_PASS
  if (resuming)
  {
    // From the cell where the last pass stopped the ray, at its t there
    // (the triangle above is only a stand-in).
    vec4 stopped = texelFetch(previousExits, pixel, 0);
    cell = hrcResumeCell(stopped);
    tLine = (hrc_real(stopped.r) + hrc_real(stopped.g)) + hrc_real(stopped.b);
    startsInside = false;
  }
#endif
  if (startsInside && (firstPass == 0 || way == 0))
  {
    discard;
  }
  hrc_real tEntry = anchorT + tLine;
  // The depth the entry pass keeps the nearest of: where the line crosses
  // the triangle, as a share of the ray's length (the rasterised window
  // depth loses its precision, and orders crossings wrongly, when near / far
  // is small). An exit at (nearly) the depth of an entry, as through a very
  // thin cell, must not win the depth test over it: exits are pushed back a
  // little. The integration pass walks from the triangle the test kept.
#ifdef HRC_ENTRY_PASS
  float depth = clamp(float(tEntry / ray.Length), 0.0, 1.0);
  depth = startsInside ? min(depth + HRC_EXIT_DEPTH_BIAS, 1.0) : depth;
  gl_FragDepth = depth;
#endif
  hrc_real tScene = hrcSceneT(ray, ndc, texelFetch(sceneDepth, pixel, 0).r);
#ifdef HRC_ENTRY_PASS
  if (tEntry >= tScene || (firstPass == 0 && !hrcEntersAfter(tLine, cell, crossed, previous)))
  {
    discard;
  }
  gl_FragData[0] = hrcEntryTriangleRecord(triangle);
#else
  // The walk's t is the line's (from its anchor); the ray's is anchorT more.
  hrc_real t = max(tLine, -anchorT);
#ifdef HRC_PROJECTION
  vec4 previous = texelFetch(previousProjection, pixel, 0);
  if (previous.a > 0.0)
  {
    hrcProjectedValue = hrc_real(previous.r);
    hrcProjectedT = hrc_real(previous.g) + hrc_real(previous.b);
  }
#endif
  if (startsInside)
  {
    t = -anchorT;
    cell = hrcLocateBackwards(cell, line, t, tLine);
    if (cell < 0)
    {
      hrcRayAccumulator none;
      none.Color = hrc_vec3(0.0);
      none.Opacity = 0.0;
      hrcWriteRay(none, hrcExitRecord(tLine, -1));
      return;
    }
  }
  hrcWalk w;
  w.Cell = cell;
  w.T = t;
  w.Step = 0;
  w.Stalled = 0;
  w.Acc.Color = hrc_vec3(0.0);
  w.Acc.Opacity = 0.0;
  w.ExitRecord = HRC_TRUNCATED_EXIT; // kept if the ray reaches the step bound
  hrcResetTrack(w.Track); // the field is not continuous from one entry to the next
  for (bool walking = true; walking;)
  {
    HRC_LOOP_TICK
    walking = false;
    int leftFace, leftTriangle;
    if (hrcWalkCells(w, ray, line, anchorT, tScene, leftFace, leftTriangle))
    {
      hrc_real tBack;
      walking = hrcReentersFoldedFace(w.Cell, leftFace, leftTriangle, line, w.T, tBack);
      if (walking)
      {
        w.T = tBack;
        w.Stalled = 0;
        hrcResetTrack(w.Track); // a new entry, as in the next pass
        ++w.Step;
      }
      else
      {
        w.ExitRecord = hrcExitRecord(w.T, w.Cell); // a later pass looks for a re-entry
      }
    }
  }
  hrcWriteRay(w.Acc, w.ExitRecord);
#endif
}
