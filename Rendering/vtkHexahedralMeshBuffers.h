// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralMeshBuffers
 * @brief   A packed hexahedral mesh in OpenGL buffers, as the GPU ray caster reads it.
 *
 * vtkHexahedralMeshBuffers owns the GPU layout of a vtkHexahedralMesh: it
 * documents it, counts its bytes (GetBytesPerCell) and its largest buffer
 * (GetLargestTextureBuffer), uploads it (Upload, UploadInvisibleCells),
 * binds it to a program (Bind) and gives the shader the only functions that
 * read it (GetShaderDeclarations: vtkHexahedralMeshBuffers.glsl). A cell
 * stores what is not derivable and nothing else:
 *
 * | buffer | texels | per |
 * |---|---|---|
 * | cellCoefficientsLow, cellCoefficientsHigh | c0..c3, c4..c7: RGBA32F, or 2 RGBA32UI holding doubles | cell |
 * | cellNeighbors | 2 RGB32I: the cells across faces 0-2 and 3-5, -1 at the boundary | cell |
 * | cellPoints | 2 RGBA32I: its 8 point indices | cell |
 * | cellFlags | R8UI: the topology bits (bits 0-6), invisible (bit 7) | cell |
 * | meshPoints | RGB32F, or 2 RGBA32UI holding a dvec4 | point |
 * | boundaryTriangles | RGBA32I: 3 point indices and the cell | boundary triangle |
 *
 * and, to rasterise the boundary, a float position per boundary point and 3
 * indices per boundary triangle in one index buffer that the entry pass draws.
 * The cell's frame is computed in the shader from its points
 * (hrcCellFrame, which calls hrcFrameOfPoints of vtkHexahedralCellFrame.glsl,
 * the twin of vtkHexahedralMesh::ComputeCellFrame, in whose
 * frame the coefficients were fitted). In single precision that is
 * 32 + 24 + 32 + 1 = 89 B per cell and 12 B per point: about 105 B per cell
 * on a large lattice, with its boundary (double precision: 121 and 32 B,
 * about 158 B). No buffer has more than 2 texels per cell or per point
 * (1 per point in single precision), so meshes of up to
 * GL_MAX_TEXTURE_BUFFER_SIZE / 2 cells fit (67 million on Mesa) if they have
 * no more points than that (half as many in double precision).
 *
 * The invisible bit is rewritten by UploadInvisibleCells when the transfer
 * function changes; the rest only when the mesh is repacked. Smooth
 * iso-surface normals add pointGradients (RGB32F per point: the mesh's point
 * gradients, GetGradientBytesPerCell), uploaded by UploadPointGradients only
 * while they are used; the isoparametric field model adds cellIsoparametric
 * (R8UI per cell: 1 where the cell takes VTK's interpolation: the
 * IsoparametricBit of vtkHexahedralMesh::CellOf::Topology, and a model
 * difference beyond half the field tolerance;
 * GetIsoparametricBytesPerCell), uploaded by UploadIsoparametricCells only
 * while that model is used.
 */

#ifndef vtkHexahedralMeshBuffers_h
#define vtkHexahedralMeshBuffers_h

#include "vtkObject.h"
#include "vtkRenderingHexRayCastModule.h" // For export macro

#include <memory> // For std::unique_ptr
#include <string> // For std::string
#include <vector> // For std::vector

class vtkHexahedralMesh;
class vtkOpenGLHelper;
class vtkOpenGLRenderWindow;
class vtkShaderProgram;
class vtkWindow;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralMeshBuffers : public vtkObject
{
public:
  static vtkHexahedralMeshBuffers* New();
  vtkTypeMacro(vtkHexahedralMeshBuffers, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Bytes per cell of this layout for `mesh`, in single or double precision.
  static double GetBytesPerCell(vtkHexahedralMesh* mesh, bool doublePrecision);

  ///@{
  /// The points' share of GetBytesPerCell, and the boundary's (the same in both precisions).
  static double GetPointBytesPerCell(vtkHexahedralMesh* mesh, bool doublePrecision);
  static double GetBoundaryBytesPerCell(vtkHexahedralMesh* mesh);
  ///@}

  /// The point gradients' bytes per cell (smooth normals), when uploaded.
  static double GetGradientBytesPerCell(vtkHexahedralMesh* mesh);

  /// The isoparametric cells' flags' bytes per cell (ISOPARAMETRIC_FIELD), when uploaded.
  static double GetIsoparametricBytesPerCell(vtkHexahedralMesh* mesh);

  /// Texels of the largest texture buffer this layout needs for `mesh`.
  static vtkIdType GetLargestTextureBuffer(vtkHexahedralMesh* mesh, bool doublePrecision);

  /**
   * Uploads the packed `mesh` (in the precision it holds) into buffers of
   * the given precision, in `window`'s context. Every cell starts visible.
   * Returns false, with the buffers released, if OpenGL refused one.
   */
  bool Upload(vtkOpenGLRenderWindow* window, vtkHexahedralMesh* mesh, bool doublePrecision);

#ifndef __VTK_WRAP__
  /// Sets the invisible bit of each cell (1 in `invisible`, one per cell) of the mesh uploaded.
  bool UploadInvisibleCells(vtkHexahedralMesh* mesh, const std::vector<unsigned char>& invisible);

  /// Uploads the mesh's point gradients (smooth normals) for the mesh uploaded.
  bool UploadPointGradients(vtkHexahedralMesh* mesh);

  /// Uploads which cells take VTK's interpolation (the isoparametric field)
  /// for the mesh uploaded: those where it is further from the fitted field
  /// than `difference` (vtkHexahedralMesh::GetCellModelDifferences).
  bool UploadIsoparametricCells(vtkHexahedralMesh* mesh, double difference);
  /// Activates the buffers' textures and sets `program`'s samplers to them.
  void Bind(vtkShaderProgram* program);
  /// Deactivates them.
  void Unbind();

  ///@{
  /**
   * The boundary triangles, with `pass`'s program (attribute vertexMC):
   * BindBoundary readies the program and its vertex array (set the
   * uniforms after it), DrawBoundary draws them.
   */
  void BindBoundary(vtkOpenGLHelper& pass);
  void DrawBoundary(vtkOpenGLHelper& pass);
  ///@}


  /// The GLSL that declares the buffers and reads them (vtkHexahedralMeshBuffers.glsl).
  static std::string GetShaderDeclarations();

  /// The cellFlags byte's bit for a cell crossed without integrating; the
  /// bits below it are the cell's topology (splits, InvertedBit).
  static constexpr unsigned InvisibleFlag = 128;
#endif

  /// Boundary triangles uploaded (0: nothing to draw).
  vtkIdType GetNumberOfBoundaryTriangles() const;

  ///@{
  /// Bytes uploaded by the last Upload, all buffers together, and by the
  /// last UploadPointGradients and UploadIsoparametricCells since.
  vtkGetMacro(UploadedBytes, size_t);
  vtkGetMacro(UploadedGradientBytes, size_t);
  vtkGetMacro(UploadedIsoparametricBytes, size_t);
  ///@}

  void ReleaseGraphicsResources(vtkWindow* window);

protected:
  vtkHexahedralMeshBuffers();
  ~vtkHexahedralMeshBuffers() override;

  size_t UploadedBytes = 0;
  size_t UploadedGradientBytes = 0;
  size_t UploadedIsoparametricBytes = 0;

private:
  vtkHexahedralMeshBuffers(const vtkHexahedralMeshBuffers&) = delete;
  void operator=(const vtkHexahedralMeshBuffers&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
