// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralLatticeSource
 * @brief   Hexahedral grids with an analytic point field, for scenes and tests.
 *
 * vtkHexahedralLatticeSource makes a vtkUnstructuredGrid of
 * Dimensions[0] x Dimensions[1] x Dimensions[2] hexahedra (or voxels) and a
 * point array "scalars" from an analytic function of the lattice coordinates
 * (u, v, w) in [0, 1]^3:
 *
 * - Shape BOX: an axis-aligned box of size Length at the origin, then turned
 *   by RotationZ degrees about its centre's z axis and moved by Translation.
 * - Shape ANNULUS: three quarters of a thick cylindrical shell (radii 1 and
 *   2, height Length[2]), a curvilinear and non-convex grid; it is the
 *   project's default scene.
 *
 * Jitter moves every interior point by up to that fraction of a cell (with
 * Seed), which makes twisted cells with non-planar faces. The field depends
 * on (u, v, w) only, so moving or turning the lattice does not change it:
 * WAVE (smooth, default), LINEAR (u + 2v + 3w), TRILINEAR
 * ((1 + u)(2 - v)(1 + 2w)), both exactly trilinear in every cell of an
 * affinely mapped box, or CONSTANT (1). MixedCells makes wedges, pyramids
 * and tetrahedra too.
 */

#ifndef vtkHexahedralLatticeSource_h
#define vtkHexahedralLatticeSource_h

#include "vtkRenderingHexRayCastModule.h" // For export macro
#include "vtkUnstructuredGridAlgorithm.h"

class vtkDoubleArray;
class vtkPoints;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralLatticeSource : public vtkUnstructuredGridAlgorithm
{
public:
  static vtkHexahedralLatticeSource* New();
  vtkTypeMacro(vtkHexahedralLatticeSource, vtkUnstructuredGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Shapes
  {
    BOX = 0,
    ANNULUS = 1
  };

  enum Fields
  {
    WAVE = 0,
    LINEAR = 1,
    TRILINEAR = 2,
    CONSTANT = 3
  };

  ///@{
  /// Number of cells along each lattice direction (default 8 x 8 x 8).
  vtkSetVector3Macro(Dimensions, int);
  vtkGetVector3Macro(Dimensions, int);
  ///@}

  ///@{
  /// BOX (default) or ANNULUS.
  vtkSetClampMacro(Shape, int, BOX, ANNULUS);
  vtkGetMacro(Shape, int);
  ///@}

  ///@{
  /// WAVE (default), LINEAR, TRILINEAR or CONSTANT.
  vtkSetClampMacro(Field, int, WAVE, CONSTANT);
  vtkGetMacro(Field, int);
  ///@}

  ///@{
  /// Size of the box (default 1 x 1 x 1); the annulus uses only Length[2].
  vtkSetVector3Macro(Length, double);
  vtkGetVector3Macro(Length, double);
  ///@}

  ///@{
  /// Rotation about the z axis through the centre, in degrees (default 0).
  vtkSetMacro(RotationZ, double);
  vtkGetMacro(RotationZ, double);
  ///@}

  ///@{
  /// Translation applied last (default 0, 0, 0).
  vtkSetVector3Macro(Translation, double);
  vtkGetVector3Macro(Translation, double);
  ///@}

  ///@{
  /// Random displacement of interior points, as a fraction of a cell (default 0).
  vtkSetClampMacro(Jitter, double, 0.0, 0.45);
  vtkGetMacro(Jitter, double);
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  ///@}

  ///@{
  /// Make VTK_VOXEL cells instead of VTK_HEXAHEDRON (BOX without rotation or jitter only).
  vtkSetMacro(UseVoxels, vtkTypeBool);
  vtkGetMacro(UseVoxels, vtkTypeBool);
  vtkBooleanMacro(UseVoxels, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Make a conforming mixed mesh instead of hexahedra only (default off): in
   * every third column of cells along z (by its x and y index) each cell is
   * two wedges, split along its bottom face's diagonal from its vertex 0;
   * elsewhere every fourth cell is six pyramids with their apex at its
   * centre (a point added, with the field at its lattice coordinates), and a
   * pyramid whose base is on the lattice's boundary is two tetrahedra; the
   * other cells are hexahedra. Every face is shared whole: quads between
   * hexahedra, wedges and pyramids' bases, triangles between wedges,
   * pyramids and tetrahedra.
   */
  vtkSetMacro(MixedCells, vtkTypeBool);
  vtkGetMacro(MixedCells, vtkTypeBool);
  vtkBooleanMacro(MixedCells, vtkTypeBool);
  ///@}

  /// The field at lattice coordinates (u, v, w) in [0, 1]^3.
  double EvaluateField(double u, double v, double w) const;

protected:
  vtkHexahedralLatticeSource();
  ~vtkHexahedralLatticeSource() override = default;

  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  /// The position of lattice coordinates (u, v, w), before jitter.
  void PlaceLattice(double u, double v, double w, double position[3]) const;
  /// The cells of MixedCells, with the pyramids' apexes added to the points.
  void MakeMixedCells(vtkUnstructuredGrid* output, vtkPoints* points, vtkDoubleArray* scalars);

  int Dimensions[3] = { 8, 8, 8 };
  int Shape = BOX;
  int Field = WAVE;
  double Length[3] = { 1.0, 1.0, 1.0 };
  double RotationZ = 0.0;
  double Translation[3] = { 0.0, 0.0, 0.0 };
  double Jitter = 0.0;
  int Seed = 1;
  vtkTypeBool UseVoxels = false;
  vtkTypeBool MixedCells = false;

private:
  vtkHexahedralLatticeSource(const vtkHexahedralLatticeSource&) = delete;
  void operator=(const vtkHexahedralLatticeSource&) = delete;
};

#endif
