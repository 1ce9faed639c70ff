// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralRayCastMapper
 * @brief   GPU ray casting of unstructured hexahedral meshes, exactly.
 *
 * vtkHexahedralRayCastMapper renders the hexahedra of a vtkUnstructuredGrid
 * with VTK's OpenGL2 back end (OpenGL 3.2 or later). It computes the same
 * integral as vtkHexahedralReferenceMapper, in the fragment shader:
 *
 * - The packed mesh (vtkHexahedralMesh) is uploaded as texture buffers once
 *   per change of the grid or of the selected array; the transfer function
 *   as a table of its nodes once per change of the volume property; a camera
 *   change uploads nothing.
 * - Rays enter by rasterising the mesh's boundary triangles that face the
 *   camera; each fragment knows its face and walks from cell to cell through
 *   the triangle planes and neighbours (a non-convex cell, see
 *   vtkHexahedralMesh::GetNumberOfNonConvexCells, is left through the
 *   triangle the ray crosses), integrating each cell's cubic with
 *   the transfer-function node crossings, Gauss-Legendre quadrature and the
 *   exact optical depth, front to back.
 * - Where the mesh is not convex or has holes, depth-peeling passes find the
 *   next entry of every ray behind its last exit and accumulate, until no
 *   ray enters again or MaximumNumberOfPasses is reached.
 * - Opaque geometry already drawn stops the rays at its depth; the volume is
 *   blended over the scene and writes no depth.
 * - The volume's matrix is honoured; distances are world distances.
 *
 * Every loop in the shader is bounded: a ray that takes MaximumStepsPerRay
 * cell steps stops there, and the number of such rays is reported once per
 * frame as a warning.
 *
 * The camera may be inside the mesh: a ray whose first boundary crossing is
 * an exit starts in the cell that holds its near-plane point, found by
 * walking back from that exit.
 *
 * The scalars are chosen as by every VTK mapper (SetScalarMode,
 * SelectScalarArray) and must be point data; a multi-component array is
 * reduced by VectorMode. The optical model is vtkHexahedralReferenceMapper's.
 *
 * **Iso-surfaces.** SetBlendModeToIsoSurface() (VTK's ISOSURFACE_BLEND)
 * shows only the iso-surfaces of the volume property's iso-surface values
 * (vtkVolumeProperty::GetIsoSurfaceValues, any number of them);
 * SetBlendModeToCompositeIsoSurface() composites them inside the volume at
 * their exact depth; COMPOSITE_BLEND (the default) ignores them. They are
 * found, shaded and counted exactly as vtkHexahedralReferenceMapper does:
 * every crossing in every cell, in order, from the monotone pieces of the
 * cubic; colour from the colour transfer function and opacity from the
 * scalar opacity function at the value; Blinn-Phong with the property's
 * ambient, diffuse, specular and power and up to 8 of the renderer's lights
 * when the property's Shade is on, unlit otherwise. Shader variants are
 * built for the parts in use only.
 *
 * SetCaptureFloatImage(true) keeps the volume's own RGBA of the last frame,
 * in 32-bit floats and before blending over the scene, for accuracy work
 * (GetFloatImage).
 *
 * @sa vtkHexahedralReferenceMapper vtkHexahedralMesh
 */

#ifndef vtkHexahedralRayCastMapper_h
#define vtkHexahedralRayCastMapper_h

#include "vtkRenderingHexRayCastModule.h" // For export macro
#include "vtkUnstructuredGridVolumeMapper.h"

#include <memory> // For std::unique_ptr

class vtkHexahedralMesh;
class vtkImageData;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralRayCastMapper
  : public vtkUnstructuredGridVolumeMapper
{
public:
  static vtkHexahedralRayCastMapper* New();
  vtkTypeMacro(vtkHexahedralRayCastMapper, vtkUnstructuredGridVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum VectorModes
  {
    MAGNITUDE = 0,
    COMPONENT = 1
  };

  /**
   * What the rays show, set with SetBlendMode: the volume (COMPOSITE_BLEND,
   * the default), its iso-surfaces alone (ISOSURFACE_BLEND, vtkVolumeMapper's
   * value), or the surfaces inside the volume (COMPOSITE_ISOSURFACE_BLEND).
   * Other modes render as COMPOSITE_BLEND, with an error.
   */
  enum BlendModes
  {
    COMPOSITE_BLEND = 0,
    ISOSURFACE_BLEND = 5,
    COMPOSITE_ISOSURFACE_BLEND = 32
  };
  void SetBlendModeToIsoSurface() { this->SetBlendMode(ISOSURFACE_BLEND); }
  void SetBlendModeToCompositeIsoSurface() { this->SetBlendMode(COMPOSITE_ISOSURFACE_BLEND); }

  ///@{
  /// Gauss-Legendre points per span (1 to 8, default 3).
  vtkSetClampMacro(NumberOfGaussPoints, int, 1, 8);
  vtkGetMacro(NumberOfGaussPoints, int);
  ///@}

  ///@{
  /// A ray stops once its opacity reaches this (default 0.99; 1 never stops).
  vtkSetClampMacro(EarlyTerminationOpacity, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationOpacity, double);
  ///@}

  ///@{
  /// Bound on the cell steps of one ray in one pass (default 10000).
  vtkSetClampMacro(MaximumStepsPerRay, int, 1, VTK_INT_MAX);
  vtkGetMacro(MaximumStepsPerRay, int);
  ///@}

  ///@{
  /// Bound on the depth-peeling passes of one frame (default 32).
  vtkSetClampMacro(MaximumNumberOfPasses, int, 1, 1024);
  vtkGetMacro(MaximumNumberOfPasses, int);
  ///@}

  ///@{
  /// How a multi-component array becomes a scalar: MAGNITUDE (default) or COMPONENT.
  vtkSetClampMacro(VectorMode, int, MAGNITUDE, COMPONENT);
  vtkGetMacro(VectorMode, int);
  vtkSetClampMacro(VectorComponent, int, 0, 3);
  vtkGetMacro(VectorComponent, int);
  ///@}

  ///@{
  /**
   * Compute in double precision (GL_ARB_gpu_shader_fp64; default off). The
   * packed mesh and transfer function are then uploaded as doubles (twice
   * the bytes of their real parts). Off: single precision throughout.
   */
  vtkSetMacro(UseDoublePrecision, bool);
  vtkGetMacro(UseDoublePrecision, bool);
  vtkBooleanMacro(UseDoublePrecision, bool);
  ///@}

  ///@{
  /// Keep the volume's float RGBA of each frame (default off).
  vtkSetMacro(CaptureFloatImage, bool);
  vtkGetMacro(CaptureFloatImage, bool);
  vtkBooleanMacro(CaptureFloatImage, bool);
  ///@}

  /**
   * The volume's premultiplied RGBA of the last frame as a float point array
   * "RGBA" the size of the renderer's viewport (CaptureFloatImage on). When
   * iso-surfaces are shown it also holds each ray's first surface crossing:
   * "SurfaceDepth" (its t, world distance from the near plane; -1 where
   * none) and "SurfaceNormal" (the unit field gradient there, world
   * coordinates), as vtkHexahedralReferenceMapper::RenderImage gives them.
   */
  vtkImageData* GetFloatImage();

  /// The packed mesh (statistics after a render).
  vtkHexahedralMesh* GetMesh();

  ///@{
  /// What the last frame did.
  vtkGetMacro(LastNumberOfPasses, int);
  vtkGetMacro(LastNumberOfTruncatedRays, vtkIdType);
  vtkGetMacro(NumberOfCellUploads, int);
  vtkGetMacro(NumberOfTransferFunctionUploads, int);
  vtkGetMacro(NumberOfShaderBuilds, int);
  ///@}

  /**
   * The most texels the packed `mesh` needs in one texture buffer (its face
   * planes, or its cells), in the given precision. Render() refuses, with an
   * error, a mesh that needs more than the context's
   * GL_MAX_TEXTURE_BUFFER_SIZE (or MaximumTextureBufferSize, if lower).
   */
  static vtkIdType GetLargestTextureBuffer(vtkHexahedralMesh* mesh, bool doublePrecision);

  ///@{
  /**
   * The most texels the mapper may put in one texture buffer: 0 (the
   * default) means the context's GL_MAX_TEXTURE_BUFFER_SIZE, and a larger
   * value is held to it. A mesh that needs more is not rendered, and an
   * error says so. Lower it to bound the GPU memory one mesh may take.
   */
  vtkSetClampMacro(MaximumTextureBufferSize, vtkIdType, 0, VTK_ID_MAX);
  vtkGetMacro(MaximumTextureBufferSize, vtkIdType);
  ///@}

  void Render(vtkRenderer* renderer, vtkVolume* volume) override;
  void ReleaseGraphicsResources(vtkWindow* window) override;

protected:
  vtkHexahedralRayCastMapper();
  ~vtkHexahedralRayCastMapper() override;

  int NumberOfGaussPoints = 3;
  double EarlyTerminationOpacity = 0.99;
  int MaximumStepsPerRay = 10000;
  int MaximumNumberOfPasses = 32;
  vtkIdType MaximumTextureBufferSize = 0;
  int VectorMode = MAGNITUDE;
  int VectorComponent = 0;
  bool CaptureFloatImage = false;
  bool UseDoublePrecision = false;
  int LastNumberOfPasses = 0;
  vtkIdType LastNumberOfTruncatedRays = 0;
  int NumberOfCellUploads = 0;
  int NumberOfTransferFunctionUploads = 0;
  int NumberOfShaderBuilds = 0;

private:
  vtkHexahedralRayCastMapper(const vtkHexahedralRayCastMapper&) = delete;
  void operator=(const vtkHexahedralRayCastMapper&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
