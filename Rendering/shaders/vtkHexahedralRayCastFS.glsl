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
// HRC_NONCONVEX (the mesh has non-convex cells, left by triangle),
// HRC_SKIP_INVISIBLE (cells whose field range is invisible and holds no iso
// value are crossed without integrating).
//VTK::Output::Dec

//VTK::HexRayCast::Dec

// Zero-length steps (a ray through an edge or vertex visits the cells around
// it at one t) allowed before the walk insists on moving forward.
#define HRC_STALL_LIMIT 4
// How far exits are pushed back in window depth in the first pass.
#define HRC_EXIT_DEPTH_BIAS 1.0e-5
// Rounding of a plane's t, in units of its operands (as in the CPU reference).
#define HRC_PLANE_ROUNDING (16.0 * HRC_EPSILON)
#define HRC_STORED_ROUNDING 8.0

// Real-valued buffers hold vec4s (single precision) or dvec4s packed as two
// uvec4 texels (double precision): hrcFetch reads the i-th vec4 either way.
uniform HRC_REAL_SAMPLER cells;       // 5 vec4 per cell: frame, coefficients
uniform isamplerBuffer cellFaces;     // 2 texels per cell: 6 face references
uniform HRC_REAL_SAMPLER facePlanes;  // 2 vec4 per face: its triangle planes
uniform isamplerBuffer faceCells;     // 1 texel per face: its two cells
uniform isamplerBuffer triangleFaces; // 1 texel per boundary triangle: 2 face + triangle
uniform HRC_REAL_SAMPLER nodeScalars; // transfer-function nodes, sorted (vec4: 4 nodes)
uniform HRC_REAL_SAMPLER nodeOptics;  // their colour and extinction
uniform int nodeCount;
uniform sampler2D sceneDepth;
uniform sampler2D previousExits;
uniform int firstPass;
uniform hrc_mat4 DCMCMatrix; // clip to shifted data coordinates
uniform hrc_mat4 MCWCMatrix; // shifted data to world coordinates
uniform vec2 viewportSize;
uniform float stopOpacity;
uniform int maximumSteps;
uniform usamplerBuffer cellInvisible; // 1 texel per cell: 1 if its field range is invisible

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
#define HRC_MAX_LIGHTS 8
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

#ifdef HRC_ISOSURFACES
// The cell being integrated, for the surfaces crossed in it.
hrc_vec4 hrcCellK0, hrcCellK1;        // its coefficients
hrc_vec3 hrcCellRows[3];              // its frame: q = rows * (x - origin)
hrc_vec3 hrcCellQ0, hrcCellDq;        // the segment's start and direction in it
hrc_real hrcCellT0;                   // the segment's start on the ray
hrc_vec3 hrcRayOrigin, hrcRayDirection;
// The ray's first surface crossing.
hrc_real hrcFirstSurfaceT = -1.0;
vec3 hrcFirstSurfaceNormal = vec3(0.0);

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
  hrc_vec3 gq = hrcTrilinearGradient(hrcCellK0, hrcCellK1, hrcCellQ0 + s * hrcCellDq);
  hrc_vec3 gData = hrcCellRows[0] * gq.x + hrcCellRows[1] * gq.y + hrcCellRows[2] * gq.z;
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
  hrc_vec3 origin = hrcUnproject(ndc, -1.0);
  hrc_vec3 span = hrcUnproject(ndc, 1.0) - origin;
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

hrc_vec4 hrcFacePlane(int face, int k)
{
  return hrcFetch(facePlanes, 2 * face + k);
}

// The cell across a face reference (2 face + side).
int hrcAcross(int ref)
{
  ivec2 pair = texelFetch(faceCells, ref >> 1).xy;
  return (ref & 1) != 0 ? pair.x : pair.y;
}

#ifdef HRC_NONCONVEX
uniform isamplerBuffer cellCorners;   // 1 texel per cell: its corner block, or -1
uniform isamplerBuffer cornerIds;     // 2 texels per block: 8 corner indices
uniform HRC_REAL_SAMPLER cornerPoints; // 1 vec4 per corner point

// The faces of a VTK hexahedron by local vertex, a quad's two triangles for
// its diagonal through corners (0, 2) or (1, 3), and each one's corner off
// the diagonal (vtkHexahedralMesh::GetFaceVertices and GetFaceTriangle).
const int hrcHexFaces[24] = int[24](0, 4, 7, 3, 1, 2, 6, 5, 0, 1, 5, 4, 3, 7, 6, 2, 0, 3, 2, 1, 4, 5, 6, 7);
const int hrcQuadTriangles[12] = int[12](0, 1, 2, 0, 2, 3, 0, 1, 3, 1, 2, 3);
const int hrcOffDiagonal[4] = int[4](1, 3, 0, 2);

// Whether p, on the plane with normal n, lies in the triangle (a, b, c),
// with a margin of 1e-4 of its perimeter squared (a ray through an edge is
// in both triangles that share it).
bool hrcInTriangle(hrc_vec3 p, hrc_vec3 a, hrc_vec3 b, hrc_vec3 c, hrc_vec3 n)
{
  hrc_real e0 = dot(cross(b - a, p - a), n);
  hrc_real e1 = dot(cross(c - b, p - b), n);
  hrc_real e2 = dot(cross(a - c, p - c), n);
  hrc_real perimeter = length(b - a) + length(c - b) + length(a - c);
  hrc_real margin = 1.0e-4 * perimeter * perimeter;
  return (e0 >= -margin && e1 >= -margin && e2 >= -margin) ||
    (e0 <= margin && e1 <= margin && e2 <= margin);
}

// Whether p, where the ray meets `plane` (a triangle plane of local face f of
// the non-convex cell with `corners` and their indices `ids`), lies on that
// triangle: of the face's two triangles the one whose off-diagonal corner
// lies on the plane; a flat face takes either.
bool hrcOnFaceTriangle(hrc_vec3 corners[8], int ids[8], int f, hrc_vec4 plane, hrc_vec3 p)
{
  hrc_vec3 q[4];
  int lowest = 0;
  for (int j = 0; j < 4; ++j)
  {
    int v = hrcHexFaces[4 * f + j];
    q[j] = corners[v];
    lowest = ids[v] < ids[hrcHexFaces[4 * f + lowest]] ? j : lowest;
  }
  int split = lowest % 2;
  // Flat within 1e-6 of its size, or within the rounding of the stored
  // plane and corners (StoredRounding in vtkHexahedralReferenceMapper).
  hrc_real size = max(max(length(q[0]), length(q[1])), max(length(q[2]), length(q[3])));
  hrc_real flatness = 1.0e-6 * (length(q[2] - q[0]) + length(q[3] - q[1])) +
    HRC_STORED_ROUNDING * HRC_EPSILON * (abs(plane.w) + size);
  hrc_real r0 = abs(dot(plane.xyz, q[hrcOffDiagonal[2 * split]]) - plane.w);
  hrc_real r1 = abs(dot(plane.xyz, q[hrcOffDiagonal[2 * split + 1]]) - plane.w);
  int t0 = 6 * split, t1 = 6 * split + 3;
  bool in0 = hrcInTriangle(p, q[hrcQuadTriangles[t0]], q[hrcQuadTriangles[t0 + 1]],
    q[hrcQuadTriangles[t0 + 2]], plane.xyz);
  bool in1 = hrcInTriangle(p, q[hrcQuadTriangles[t1]], q[hrcQuadTriangles[t1 + 1]],
    q[hrcQuadTriangles[t1 + 2]], plane.xyz);
  if (r0 <= flatness && r1 <= flatness)
  {
    return in0 || in1;
  }
  return r0 <= r1 ? in0 : in1;
}
#endif

// Whether the ray leaves through plane k of the face `ref` at or after
// tEnter (as hrcExitOf counts it), and where (tPlane, within rounding).
bool hrcLeavesThrough(int ref, int k, hrcRay ray, hrc_real originSize, hrc_real speed,
  hrc_real tEnter, hrc_real tError, bool ahead, out hrc_vec4 plane, out hrc_real tPlane,
  out hrc_real rounding)
{
  hrc_real side = (ref & 1) != 0 ? -1.0 : 1.0;
  plane = hrcFacePlane(ref >> 1, k);
  hrc_real rate = dot(plane.xyz, ray.Direction);
  tPlane = 0.0;
  rounding = 0.0;
  if (!(side * rate > 0.0))
  {
    return false;
  }
  tPlane = (plane.w - dot(plane.xyz, ray.Origin)) / rate;
  rounding = HRC_PLANE_ROUNDING * (abs(plane.w) + originSize + abs(tPlane) * speed) / abs(rate);
  return ahead ? tPlane > tEnter : tPlane >= tEnter - tError - rounding;
}

// The exit t from the chosen plane, with tError updated (see hrcExitOf).
hrc_real hrcExitAt(hrc_real best, hrc_real bestError, hrc_real tEnter, inout hrc_real tError,
  int exitRef)
{
  if (exitRef < 0)
  {
    return tEnter;
  }
  tError = best > tEnter ? bestError : max(bestError, tError);
  return max(best, tEnter);
}

#ifdef HRC_NONCONVEX
// hrcExitOf for a non-convex cell (corner block `block`): the nearest
// triangle the ray crosses, the nearest plane only if it crosses none
// (rounding). Apart from the convex cells' search, so that those, most
// cells of most meshes, do not pay for the corners and the triangle tests.
hrc_real hrcExitOfNonConvex(int refs[6], int block, hrcRay ray, hrc_real tEnter,
  inout hrc_real tError, bool ahead, out int exitRef)
{
  ivec4 low = texelFetch(cornerIds, 2 * block), high = texelFetch(cornerIds, 2 * block + 1);
  int ids[8] = int[8](low.x, low.y, low.z, low.w, high.x, high.y, high.z, high.w);
  hrc_vec3 corners[8];
  for (int v = 0; v < 8; ++v)
  {
    corners[v] = hrcFetch(cornerPoints, ids[v]).xyz;
  }
  hrc_real originSize = length(ray.Origin), speed = length(ray.Direction);
  hrc_real best = hrc_real(3.0e38), bestError = 0.0;
  hrc_real bestOnTriangle = hrc_real(3.0e38), errorOnTriangle = 0.0;
  int refOnTriangle = -1;
  exitRef = -1;
  for (int f = 0; f < 6; ++f)
  {
    for (int k = 0; k < 2; ++k)
    {
      hrc_vec4 plane;
      hrc_real tPlane, rounding;
      if (!hrcLeavesThrough(refs[f], k, ray, originSize, speed, tEnter, tError, ahead, plane,
            tPlane, rounding))
      {
        continue;
      }
      if (tPlane < best)
      {
        best = tPlane;
        bestError = rounding;
        exitRef = refs[f];
      }
      if (tPlane < bestOnTriangle &&
        hrcOnFaceTriangle(corners, ids, f, plane, ray.Origin + tPlane * ray.Direction))
      {
        bestOnTriangle = tPlane;
        errorOnTriangle = rounding;
        refOnTriangle = refs[f];
      }
    }
  }
  if (refOnTriangle >= 0)
  {
    best = bestOnTriangle;
    bestError = errorOnTriangle;
    exitRef = refOnTriangle;
  }
  return hrcExitAt(best, bestError, tEnter, tError, exitRef);
}
#endif

// Exit of `cell` for a ray inside it since tEnter: the nearest plane the ray
// leaves through (tEnter, with no face, if none qualifies). A plane's t is the
// same in both cells of a face. Planes behind tEnter by more than the rounding
// of both (tError for tEnter, which is updated, and the plane's own) are
// skipped: the other triangle of a folded face can be behind the ray and send
// it back. With `ahead`, every plane at or behind tEnter is skipped. A
// non-convex cell is left through the triangle crossed (hrcExitOfNonConvex).
hrc_real hrcExitOf(int cell, hrcRay ray, hrc_real tEnter, inout hrc_real tError, bool ahead,
  out int exitRef)
{
  ivec3 first = texelFetch(cellFaces, 2 * cell).xyz;
  ivec3 second = texelFetch(cellFaces, 2 * cell + 1).xyz;
  int refs[6] = int[6](first.x, first.y, first.z, second.x, second.y, second.z);
#ifdef HRC_NONCONVEX
  int block = texelFetch(cellCorners, cell).r;
  if (block >= 0)
  {
    return hrcExitOfNonConvex(refs, block, ray, tEnter, tError, ahead, exitRef);
  }
#endif
  hrc_real originSize = length(ray.Origin), speed = length(ray.Direction);
  hrc_real best = hrc_real(3.0e38), bestError = 0.0;
  exitRef = -1;
  for (int f = 0; f < 6; ++f)
  {
    for (int k = 0; k < 2; ++k)
    {
      hrc_vec4 plane;
      hrc_real tPlane, rounding;
      if (hrcLeavesThrough(refs[f], k, ray, originSize, speed, tEnter, tError, ahead, plane,
            tPlane, rounding) &&
        tPlane < best)
      {
        best = tPlane;
        bestError = rounding;
        exitRef = refs[f];
      }
    }
  }
  return hrcExitAt(best, bestError, tEnter, tError, exitRef);
}

// The cell that holds the ray's origin (t = 0), walking backwards from the
// cell where it first leaves the mesh through the planes it entered by;
// -1 if that walk leaves the mesh first.
int hrcLocateBackwards(int cell, hrcRay ray)
{
  for (int step = 0; step < maximumSteps && cell >= 0; ++step)
  {
    ivec3 first = texelFetch(cellFaces, 2 * cell).xyz;
    ivec3 second = texelFetch(cellFaces, 2 * cell + 1).xyz;
    int refs[6] = int[6](first.x, first.y, first.z, second.x, second.y, second.z);
    hrc_real latest = hrc_real(-3.0e38);
    int entryRef = -1;
    for (int f = 0; f < 6; ++f)
    {
      hrc_real side = (refs[f] & 1) != 0 ? -1.0 : 1.0;
      for (int k = 0; k < 2; ++k)
      {
        hrc_vec4 plane = hrcFacePlane(refs[f] >> 1, k);
        hrc_real rate = dot(plane.xyz, ray.Direction);
        if (side * rate < 0.0)
        {
          hrc_real tPlane = (plane.w - dot(plane.xyz, ray.Origin)) / rate;
          if (tPlane > latest)
          {
            latest = tPlane;
            entryRef = refs[f];
          }
        }
      }
    }
    if (latest <= 0.0 || entryRef < 0)
    {
      return cell;
    }
    cell = hrcAcross(entryRef);
  }
  return -1;
}

// The field along the ray in `cell` from t0 on, as a cubic in t - t0 (and,
// with iso-surfaces, the cell's frame for their normals).
hrc_vec4 hrcCellCubic(int cell, hrcRay ray, hrc_real t0)
{
  hrc_vec4 a0 = hrcFetch(cells, 5 * cell);
  hrc_vec4 a1 = hrcFetch(cells, 5 * cell + 1);
  hrc_vec4 a2 = hrcFetch(cells, 5 * cell + 2);
  hrc_vec4 a3 = hrcFetch(cells, 5 * cell + 3);
  hrc_vec4 a4 = hrcFetch(cells, 5 * cell + 4);
  hrc_vec3 x = ray.Origin + t0 * ray.Direction - a0.xyz;
  hrc_vec3 q0 = hrc_vec3(dot(a1.xyz, x), dot(a2.xyz, x), dot(a3.xyz, x));
  hrc_vec3 dq = hrc_vec3(dot(a1.xyz, ray.Direction), dot(a2.xyz, ray.Direction),
    dot(a3.xyz, ray.Direction));
  hrc_vec4 f = hrcRayCubic(hrc_vec4(a0.w, a1.w, a2.w, a3.w), a4, q0, dq);
#ifdef HRC_ISOSURFACES
  hrcCellK0 = hrc_vec4(a0.w, a1.w, a2.w, a3.w);
  hrcCellK1 = a4;
  hrcCellRows = hrc_vec3[3](a1.xyz, a2.xyz, a3.xyz);
  hrcCellQ0 = q0;
  hrcCellDq = dq;
  hrcCellT0 = t0;
  hrcRayOrigin = ray.Origin;
  hrcRayDirection = ray.Direction;
#endif
  return f;
}

void hrcIntegrateCell(int cell, hrcRay ray, hrc_real t0, hrc_real t1, inout hrcRayAccumulator acc,
  inout hrcIsoTrack track)
{
  hrcIntegrateSegment(hrcCellCubic(cell, ray, t0), t1 - t0, hrc_real(stopOpacity), acc, track);
}

#ifdef HRC_SKIP_INVISIBLE
// Crosses a cell whose field range is invisible without integrating it (the
// C++ walk's PassInvisibleCell): always without iso-surfaces; with them,
// unless the field jumps over one at its entry face, the track carried through.
bool hrcPassInvisibleCell(int cell, hrcRay ray, hrc_real t0, hrc_real t1, inout hrcIsoTrack track)
{
  if (texelFetch(cellInvisible, cell).r == 0u)
  {
    return false;
  }
#ifdef HRC_ISOSURFACES
  return hrcPassSegment(hrcCellCubic(cell, ray, t0), t1 - t0, track);
#else
  return true;
#endif
}
#endif

void main()
{
  hrc_vec2 ndc = hrc_vec2(gl_FragCoord.xy) / hrc_vec2(viewportSize) * 2.0 - 1.0;
  hrcRay ray = hrcPixelRay(ndc);
  int triangle = texelFetch(triangleFaces, gl_PrimitiveID).r;
  hrc_vec4 plane = hrcFacePlane(triangle >> 1, triangle & 1);
  hrc_real rate = dot(plane.xyz, ray.Direction);
  // A triangle the ray leaves through counts only in the first pass, where
  // it is the first crossing of a ray that starts inside the mesh.
  bool startsInside = !(rate < 0.0);
  if (startsInside && (firstPass == 0 || rate == 0.0))
  {
    discard;
  }
  hrc_real tEntry = (plane.w - dot(plane.xyz, ray.Origin)) / rate;
  // An exit drawn at (nearly) the depth of an entry, as through a very thin
  // cell, must not win the depth test over it: push exits back a little.
  // Both passes write the same depth, so the second pass's EQUAL test holds.
  gl_FragDepth = startsInside ? min(gl_FragCoord.z + HRC_EXIT_DEPTH_BIAS, 1.0) : gl_FragCoord.z;
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  hrc_real tScene = hrcSceneT(ray, ndc, texelFetch(sceneDepth, pixel, 0).r);
#ifdef HRC_ENTRY_PASS
  float previous = texelFetch(previousExits, pixel, 0).r;
  if (tEntry >= tScene || (firstPass == 0 && (previous < 0.0 || tEntry <= previous)))
  {
    discard;
  }
  gl_FragData[0] = vec4(0.0);
#else
  int cell = texelFetch(faceCells, triangle >> 1).x;
  hrc_real t = max(tEntry, hrc_real(0.0));
  if (startsInside)
  {
    cell = hrcLocateBackwards(cell, ray);
    t = 0.0;
    if (cell < 0)
    {
      gl_FragData[0] = vec4(0.0);
      gl_FragData[1] = vec4(float(tEntry));
#ifdef HRC_CAPTURE_SURFACES
      gl_FragData[2] = vec4(0.0);
      gl_FragData[3] = vec4(0.0);
#endif
      return;
    }
  }
  hrcRayAccumulator acc;
  acc.Color = hrc_vec3(0.0);
  acc.Opacity = 0.0;
  float exitT = -1.0; // stays -1 if the ray reaches the step bound
  int stalled = 0;     // zero-length steps in a row
  hrcIsoTrack track;   // the field is not continuous from one entry to the next
  track.Value = 0.0;
  track.Band = -1.0;
  track.Surface = -1;
  track.Near = false;
  // The entry comes from rasterisation, whose coverage is decided on a
  // sub-pixel grid: the ray may miss the entry triangle by a fraction of a
  // pixel, so in the first cell every leaving plane counts.
  hrc_real tError = hrc_real(3.0e38);
  for (int step = 0; step < maximumSteps; ++step)
  {
    int exitRef;
    hrc_real tExit = hrcExitOf(cell, ray, t, tError, stalled >= HRC_STALL_LIMIT, exitRef);
    stalled = tExit > t ? 0 : stalled + 1;
    hrc_real tEnd = min(tExit, tScene);
#ifdef HRC_SKIP_INVISIBLE
    if (tEnd > t && !hrcPassInvisibleCell(cell, ray, t, tEnd, track))
#else
    if (tEnd > t)
#endif
    {
      hrcIntegrateCell(cell, ray, t, tEnd, acc, track);
    }
    if (acc.Opacity >= stopOpacity || tExit >= tScene)
    {
      exitT = 3.0e38; // done: nothing behind counts
      break;
    }
    int next = exitRef < 0 ? -1 : hrcAcross(exitRef);
    t = tExit;
    if (next < 0)
    {
      exitT = float(tExit); // left the mesh: a later pass looks for a re-entry
      break;
    }
    cell = next;
  }
  gl_FragData[0] = vec4(vec3(acc.Color), float(acc.Opacity));
  gl_FragData[1] = vec4(exitT);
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
#endif
}
