// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralMesh
 * @brief   Hexahedral cells of an unstructured grid, packed for ray casting.
 *
 * vtkHexahedralMesh turns the hexahedra and voxels of a vtkUnstructuredGrid
 * (and its wedges, pyramids and tetrahedra, as hexahedra whose collapsed
 * edges repeat a corner) and one scalar array into what a ray caster needs
 * to walk from cell to cell and to write the field along a ray as a cubic:
 *
 * - **Shift.** All positions are stored relative to the centre of the grid's
 *   bounds (kept in double), so a mesh far from the origin loses no precision.
 * - **Cells.** Each cell has a local affine frame: the origin at the mean of
 *   its 8 vertices and the axes equal to half its mean edge vectors along the
 *   three parametric directions, so that a parallelepiped's vertices sit at
 *   (+-1, +-1, +-1). In that frame the field is fitted as
 *   f = c0 + c1 u + c2 v + c3 w + c4 uv + c5 vw + c6 uw + c7 uvw
 *   through the 8 vertex values. The fit is exact at the vertices for every
 *   cell, equal to VTK's trilinear interpolation for every parallelepiped, and
 *   well conditioned (1-norm condition number 8 for a parallelepiped,
 *   whatever its position, size or orientation). A ray stays a ray in the
 *   frame and keeps its parameter t. A wedge fits only 1 u v w uw vw, a
 *   pyramid 1 u v w uv, a tetrahedron 1 u v w, through its corners (VTK's
 *   interpolation for tetrahedra and affine wedges; see
 *   Documentation/MixedCells.md). SetCoefficientFrame(GLOBAL_FRAME) gives
 *   the original method's fit in global x, y, z instead, for comparison; it is
 *   singular for common cells (a cube turned 45 degrees about z).
 * - **Points.** The points the cells use, numbered in the order of their
 *   input ids; each cell lists its 8 (CellOf::PointIds), so that the walk's
 *   exit test (vtkHexahedralWalk.h) reads the positions the cells share.
 * - **Faces.** Each quad face is split along the diagonal through its lowest
 *   point id, so both cells that share it split it the same way (the
 *   cells' CellOf::Topology bits). Faces are matched by their sorted point
 *   ids (a triangle's by its 3, whichever corner its layout repeats; a face
 *   of fewer points is none), bucketed by the lowest (a counting sort, O(n)), and each cell lists
 *   the cell across each of its 6 faces (CellOf::Neighbors, -1 at the
 *   boundary). Unmatched faces whose points sit at the positions of
 *   another's (blocks appended without merging their points) are matched
 *   as if those points were merged, with a warning. Faces shared by more
 *   than two cells, and faces that share only three of their points with
 *   another face (found by sorting the boundary faces' point triples), are
 *   boundary and counted in a warning.
 * - **Boundary.** The triangles of boundary faces, with their cell, for rays
 *   to enter the mesh.
 *
 * Packing is redone by Update() only when the grid, the array, the selected
 * component or this object's settings have changed since the last packing
 * (their MTime); camera or transfer-function changes never repack. It runs
 * in O(n), in parallel with vtkSMPTools for the per-point, per-cell and
 * per-face work (on its STDThread backend where the default is Sequential,
 * as in Debian's VTK, and VTK_SMP_BACKEND_IN_USE names none), and reports
 * progress with vtkCommand::ProgressEvent.
 *
 * Higher-order cells (and cells listing more points than their corners)
 * are rendered as linear cells through their corners, with a warning. Bad
 * input never modifies the grid and never crashes: cells of other types
 * (polyhedra, 2D cells), cells with out-of-range point ids, NaN coordinates
 * or NaN scalars (at a vertex, or the cell's own with cell data) are
 * skipped; hexahedra with repeated points in no wedge, pyramid or
 * tetrahedron pattern (fitted by least squares), cells with zero volume or
 * a negative Jacobian are packed as they are; each kind is reported once
 * per packing with its count and the first offending input cell id.
 *
 * The frame is a function of the cell's stored points (ComputeCellFrame),
 * computed in the precision of the arrays and fitted to in double, so the
 * GPU computes it again from the same points instead of storing it
 * (vtkHexahedralMeshBuffers owns that layout and counts its bytes).
 *
 * This object's own arrays (GetArrays, GetArrayBytes), which the C++ ray
 * caster reads and the GPU uploads from, are in double precision by default,
 * or, with UseDoublePrecision off, in single precision: the packing computes
 * in double (the frames from the points rounded to float) and rounds each
 * stored value once, about two thirds of the bytes (blunt fin: 196 B per
 * cell instead of 306 B).
 */

#ifndef vtkHexahedralMesh_h
#define vtkHexahedralMesh_h

#include "vtkObject.h"
#include "vtkRenderingHexRayCastModule.h" // For export macro

#include <memory> // For std::unique_ptr

class vtkDataArray;
class vtkUnstructuredGrid;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralMesh : public vtkObject
{
public:
  static vtkHexahedralMesh* New();
  vtkTypeMacro(vtkHexahedralMesh, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum CoefficientFrames
  {
    LOCAL_FRAME = 0,
    GLOBAL_FRAME = 1
  };

  ///@{
  /**
   * Frame in which the trilinear coefficients are fitted: LOCAL_FRAME
   * (default, well conditioned) or GLOBAL_FRAME (the original method's fit
   * in global x, y, z, kept for comparison).
   */
  vtkSetClampMacro(CoefficientFrame, int, LOCAL_FRAME, GLOBAL_FRAME);
  vtkGetMacro(CoefficientFrame, int);
  ///@}

  ///@{
  /**
   * Precision of the packed arrays (GetArrays): double (default) or, when
   * off, single. Changing it repacks.
   */
  vtkSetMacro(UseDoublePrecision, bool);
  vtkGetMacro(UseDoublePrecision, bool);
  vtkBooleanMacro(UseDoublePrecision, bool);
  ///@}

  /**
   * Pack `grid` with the point array `scalars`, or with the cell array
   * `scalars` if `cellData` is true. `component` selects a component of a
   * multi-component array; -1 takes its magnitude. A point array gives each
   * cell the trilinear field through its vertices' values; a cell array
   * gives it its own value, constant (coefficients (v, 0, ..., 0)), as VTK
   * draws cell data. Packs only if something changed since the last call;
   * returns true if it packed. On input it cannot use at all (no grid, no
   * hexahedra, no or wrong scalars) it reports an error, empties the mesh
   * and returns true.
   */
  bool Update(
    vtkUnstructuredGrid* grid, vtkDataArray* scalars, int component = 0, bool cellData = false);

  /// Whether the last packing's scalars were cell data (Update's `cellData`).
  bool GetCellData() const;

  /// Number of times the mesh has been packed (tests use it).
  vtkGetMacro(PackCount, int);

  ///@{
  /// Sizes of the packed mesh (a face shared by two cells counts once).
  vtkIdType GetNumberOfCells() const;
  vtkIdType GetNumberOfFaces() const;
  vtkIdType GetNumberOfBoundaryTriangles() const;
  ///@}

  /// Bytes of this object's own arrays, in their precision (what the C++ ray caster reads).
  size_t GetArrayBytes() const;

  /**
   * Largest 1-norm condition number of a cell's fitting system, over the
   * cells whose 8 vertices determine a trilinear field. A diagnostic: it is
   * computed on the first request after a packing (the packing solves each
   * system without inverting it), from the stored points and frames.
   */
  double GetWorstConditionNumber() const;

  /// Scalar range of the packed vertices.
  vtkGetVector2Macro(ScalarRange, double);

  /**
   * The field's gradient at each packed point, in data coordinates: the
   * mean, over the cells that use the point, of their fitted field's
   * gradient there (as vtkGradientFilter averages cell derivatives at a
   * point). Continuous across cells, for smooth iso-surface normals. 3 floats
   * per point (ArraysOf::Points' numbering), computed on the first request
   * after a packing and kept with it.
   */
  void GetPointGradient(vtkIdType point, double gradient[3]) const;
#ifndef __VTK_WRAP__
  const float* GetPointGradients() const;

  /**
   * Per cell, how far VTK's (isoparametric) interpolation is from the fitted
   * field, in scalar units: the largest difference over the 5^3 parametric
   * points (0, 1/4, 1/2, 3/4, 1 along each direction), 0 in the cells the
   * IsoparametricBit leaves out. The isoparametric field model takes VTK's
   * interpolation only where this exceeds half its tolerance. Computed when
   * first asked after a packing, in parallel.
   */
  const float* GetCellModelDifferences() const;
#endif

  /// The shift subtracted from every position (centre of the grid's bounds).
  vtkGetVector3Macro(Shift, double);

  /// The diagonal of the grid's bounds (1 if they are empty or not finite).
  vtkGetMacro(Length, double);

  ///@{
  /// What the last packing skipped or flagged.
  vtkGetMacro(NumberOfSkippedCells, vtkIdType);
  vtkGetMacro(NumberOfDegenerateCells, vtkIdType);
  vtkGetMacro(NumberOfInvertedCells, vtkIdType);
  vtkGetMacro(NumberOfUnderdeterminedCells, vtkIdType);
  /// Cells where VTK's (isoparametric) interpolation differs from the
  /// fitted field (CellOf::Topology's IsoparametricBit).
  vtkGetMacro(NumberOfIsoparametricCells, vtkIdType);
  /// Of those, the cells where it differs by more than `difference` (scalar
  /// units) at a parametric point of GetCellModelDifferences.
  vtkIdType GetNumberOfCellsWhereModelsDiffer(double difference) const;
  vtkGetMacro(NumberOfBoundaryPoints, vtkIdType);
  vtkGetMacro(NumberOfNonManifoldFaces, vtkIdType);
  vtkGetMacro(NumberOfPartiallyMatchedFaces, vtkIdType);
  /// Points of boundary faces at the position of another, taken as it.
  vtkGetMacro(NumberOfMergedPoints, vtkIdType);
  ///@}

  /// Points that the packed cells use (ArraysOf::Points).
  vtkIdType GetNumberOfPoints() const;

  ///@{
  /// Access for tests and inspection, by packed cell index.
  vtkIdType GetInputCellId(vtkIdType cell) const;
  void GetCellCoefficients(vtkIdType cell, double coefficients[8]) const;
  /// The cell across local face `face` (0 to 5), -1 at the boundary.
  vtkIdType GetCellNeighbor(vtkIdType cell, int face) const;
  double GetCellConditionNumber(vtkIdType cell) const;
  /// The fitted field of `cell` at a world point.
  double EvaluateField(vtkIdType cell, const double worldPoint[3]) const;
  /// Plane (nx, ny, nz, d) of triangle 0 or 1 of local face `face` of
  /// `cell`, out of it, in world space, from the stored points (the walk
  /// does not use it).
  void GetCellFacePlane(vtkIdType cell, int face, int triangle, double plane[4]) const;
  ///@}

#ifndef __VTK_WRAP__
  template <typename Real>
  struct CellOf
  {
    Real Origin[3];     ///< frame origin, shifted coordinates
    Real ToLocal[3][3]; ///< rows: local = ToLocal * (x - Origin)
    Real Coefficients[8];
    int Neighbors[6]; ///< the cell across each local face (GetFaceVertices), -1 at the boundary
    /// Its vertices (VTK_HEXAHEDRON order; a wedge's, pyramid's or
    /// tetrahedron's with repeats) in ArraysOf::Points, numbered in
    /// the order of their input point ids.
    int PointIds[8];
    /// Bit f (0 to 5): local face f is split along its diagonal through
    /// positions (1, 3) of GetFaceVertices (GetFaceTriangle's split 1); bit
    /// InvertedBit: the cell's vertex order is inverted (negative Jacobian),
    /// so its faces' vertex order turns inwards; bit IsoparametricBit: the
    /// field VTK interpolates (isoparametrically) differs from the fitted one
    /// inside the cell (it is not a parallelepiped, an affine wedge or a
    /// tetrahedron).
    int Topology;
  };
  static constexpr int InvertedBit = 6;
  /// Not in the GPU's flag byte: uploaded apart, only while the isoparametric
  /// field is drawn (vtkHexahedralMeshBuffers::UploadIsoparametricCells).
  static constexpr int IsoparametricBit = 8;
  template <typename Real>
  struct BoundaryTriangleOf
  {
    Real Points[3][3]; ///< shifted coordinates
    int PointIds[3]; ///< in ArraysOf::Points, in the order of the face (out of its cell)
    int Cell;        ///< the cell it bounds
  };
  using Cell = CellOf<double>;
  using BoundaryTriangle = BoundaryTriangleOf<double>;

  /// The packed arrays in one precision.
  template <typename Real>
  struct ArraysOf
  {
    using RealType = Real;
    const CellOf<Real>* Cells = nullptr;
    const BoundaryTriangleOf<Real>* BoundaryTriangles = nullptr;
    const Real* Points = nullptr; ///< 3 per point the cells use (CellOf::PointIds), shifted
  };
  ///@{
  /**
   * The packed arrays, if the mesh holds them in that precision
   * (UseDoublePrecision); else all null and false. Computed in double
   * precision (but for the frames, computed in the arrays' precision from
   * the rounded points), they are rounded once to float when single
   * precision is used.
   */
  bool GetArrays(ArraysOf<double>& arrays) const;
  bool GetArrays(ArraysOf<float>& arrays) const;
  ///@}

  /// f(arrays) on the arrays the mesh holds, in whichever precision.
  template <class F>
  auto VisitArrays(F&& f) const
  {
    ArraysOf<float> singles;
    if (this->GetArrays(singles))
    {
      return f(singles);
    }
    ArraysOf<double> doubles;
    this->GetArrays(doubles);
    return f(doubles);
  }
  /**
   * 2 per cell: bounds on the field inside it (low, high), the fitted field's
   * range over the box that holds its corners in its frame (a trilinear
   * polynomial takes its extremes over a box at the box's corners), widened
   * by 1e-3 of the box and rounded outwards. A ray renderer may cross a cell
   * without integrating where the transfer function is invisible on that range.
   */
  const float* GetCellScalarRanges() const;

  ///@{
  /**
   * A cell's frame from its 8 vertices (VTK_HEXAHEDRON order, shifted
   * coordinates), in the arrays' precision: the origin at their mean, and the
   * rows of the inverse of the axes (half the mean edge vectors along the
   * three parametric directions), local = toLocal * (x - origin). A cell
   * whose axes are (nearly) coplanar, |det| <= 1e-12 |u| |v| |w|, gets the
   * identity instead, and false. The shader's hrcFrameOfPoints
   * (vtkHexahedralCellFrame.glsl) is its twin (TestHexahedralWalk checks it).
   */
  static bool ComputeCellFrame(const float vertices[8][3], float origin[3], float toLocal[3][3]);
  static bool ComputeCellFrame(const double vertices[8][3], double origin[3], double toLocal[3][3]);
  ///@}

  /// The 4 vertices (VTK_HEXAHEDRON order) of local face f (0 to 5, as in Cell::Neighbors).
  static const int* GetFaceVertices(int f);
  /**
   * Triangle t (0 or 1) of a quad face, as 3 positions (0 to 3) in its
   * GetFaceVertices, for the split along the diagonal through positions
   * (0, 2) (split 0) or (1, 3) (split 1). A face is split along the diagonal
   * through its lowest point id, so the two cells that share it split it alike.
   */
  static const int* GetFaceTriangle(int split, int t);
#endif

protected:
  vtkHexahedralMesh();
  ~vtkHexahedralMesh() override;

  int CoefficientFrame = LOCAL_FRAME;
  bool UseDoublePrecision = true;
  int PackCount = 0;
  double ScalarRange[2] = { 0.0, 0.0 };
  double Shift[3] = { 0.0, 0.0, 0.0 };
  double Length = 1.0;
  vtkIdType NumberOfSkippedCells = 0;
  vtkIdType NumberOfDegenerateCells = 0;
  vtkIdType NumberOfInvertedCells = 0;
  vtkIdType NumberOfIsoparametricCells = 0;
  vtkIdType NumberOfUnderdeterminedCells = 0;
  vtkIdType NumberOfBoundaryPoints = 0;
  vtkIdType NumberOfNonManifoldFaces = 0;
  vtkIdType NumberOfPartiallyMatchedFaces = 0;
  vtkIdType NumberOfMergedPoints = 0;

private:
  vtkHexahedralMesh(const vtkHexahedralMesh&) = delete;
  void operator=(const vtkHexahedralMesh&) = delete;

  void Pack(vtkUnstructuredGrid* grid, vtkDataArray* scalars, int component, bool cellData);
  ///@{
  /// Pack's stages, in order (vtkHexahedralMesh.cxx).
  struct PackState;
  void ReadPoints(PackState& s);
  bool GatherCells(PackState& s);
  void NumberPoints(PackState& s);
  void FitCells(PackState& s);
  void MatchFaces(PackState& s);
  void BuildBoundary(PackState& s);
  ///@}
  /// FitCells's count and report of the cells its flags (one a cell) mark.
  void CountFlaggedCells(const unsigned char* cellFlags, vtkIdType nCells);
  void ReportProgress(double progress);

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
