// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralRayCastMapper
 * @brief   Exact ray casting of unstructured hexahedral meshes, on the GPU or the CPU.
 *
 * vtkHexahedralRayCastMapper is the mapper users create. Like
 * vtkSmartVolumeMapper it renders each frame on one of two paths, chosen by
 * SetRequestedRenderMode:
 *
 * - GPURenderMode: its OpenGL ray caster, described below;
 * - CPURenderMode: the C++ ray caster (vtkHexahedralReferenceMapper's Render,
 *   sharing this mapper's packed mesh and options), parallel over tiles of the image;
 * - DefaultRenderMode (the default): the CPU path where OpenGL is a software
 *   rasterizer (Mesa's llvmpipe, softpipe or SWR, OSMesa, Windows' GDI
 *   Generic), where double precision is asked for and the context lacks
 *   GL_ARB_gpu_shader_fp64, or where the mesh needs more texels than the
 *   context's texture buffers hold; the GPU path otherwise.
 *
 * GetLastUsedRenderMode says which path drew the last frame.
 *
 * The GPU path renders the hexahedra with VTK's OpenGL2 back end (OpenGL 3.2
 * or later). It computes the same integral as vtkHexahedralReferenceMapper,
 * in the fragment shader:
 *
 * - The packed mesh (vtkHexahedralMesh) is uploaded as texture buffers once
 *   per change of the grid or of the selected array; the transfer function
 *   as a table of its nodes once per change of the volume property; a camera
 *   change uploads nothing.
 * - Rays enter by rasterising the mesh's boundary triangles, which keeps
 *   each pixel's nearest entry triangle; a pass over the whole target then
 *   walks every pixel's ray from its triangle from cell to cell, leaving each through the
 *   triangle its line crosses outwards (the watertight test of
 *   vtkHexahedralWalk.h, the same in C++ and GLSL, decided from the points
 *   the cells share), integrating each cell's cubic with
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
 * cell steps in one pass stops there, and the number of such rays is
 * reported once per frame as a warning. On a software rasterizer, which ends
 * a shader's loops after a fixed count (llvmpipe), a pass walks at most 256
 * cells of a ray and the next pass goes on from there.
 *
 * The camera may be inside the mesh: a ray whose first boundary crossing is
 * an exit starts in the cell that holds its near-plane point, found by
 * walking back from that exit.
 *
 * The scalars are chosen as by every VTK mapper (SetScalarMode,
 * SelectScalarArray): point data, a trilinear field in each cell, or cell
 * data (SetScalarModeToUseCellData, UseCellFieldData), a constant in each
 * cell, whose emission and absorption are then exact closed forms. A
 * multi-component array is reduced by VectorMode. The optical model is vtkHexahedralReferenceMapper's.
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
 * when the property's Shade is on, unlit otherwise, with smooth normals by
 * default (SetSurfaceNormalMode). Shader variants are built for the parts in
 * use only.
 *
 * **Intensity projections.** SetBlendModeToMaximumIntensity() and
 * SetBlendModeToMinimumIntensity() show the largest or smallest value of the
 * field along each ray, exact (in each cell the cubic's extreme over the
 * segment, at an end or an extremum inside), coloured by the colour transfer
 * function at that value with the scalar opacity function's value as opacity,
 * premultiplied, as vtkGPUVolumeRayCastMapper maps them. The GPU path's
 * passes carry the extreme so far from one to the next. The float capture
 * adds "ProjectedScalar" and "ProjectedDepth" (t along the ray, -1 where it
 * met no cell).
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
#include "vtkHexahedralVolumeMapper.h"

#include <memory> // For std::unique_ptr

class vtkHexahedralMesh;
class vtkHexahedralReferenceMapper;
class vtkImageData;
class vtkRenderWindow;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralRayCastMapper : public vtkHexahedralVolumeMapper
{
public:
  static vtkHexahedralRayCastMapper* New();
  vtkTypeMacro(vtkHexahedralRayCastMapper, vtkHexahedralVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * The paths a frame can take, with vtkSmartVolumeMapper's values
   * (its RayCastRenderMode is the CPU path).
   */
  enum RenderModes
  {
    DefaultRenderMode = 0,
    CPURenderMode = 1,
    GPURenderMode = 2,
    UndefinedRenderMode = 4
  };

  ///@{
  /// The path asked for: DefaultRenderMode (the default), CPURenderMode or GPURenderMode.
  vtkSetClampMacro(RequestedRenderMode, int, DefaultRenderMode, GPURenderMode);
  vtkGetMacro(RequestedRenderMode, int);
  void SetRequestedRenderModeToDefault() { this->SetRequestedRenderMode(DefaultRenderMode); }
  void SetRequestedRenderModeToCPU() { this->SetRequestedRenderMode(CPURenderMode); }
  void SetRequestedRenderModeToGPU() { this->SetRequestedRenderMode(GPURenderMode); }
  ///@}

  /// The path that drew the last frame: CPURenderMode, GPURenderMode, or UndefinedRenderMode before any.
  vtkGetMacro(LastUsedRenderMode, int);

  /**
   * Whether the window's OpenGL is a software rasterizer (its GL_RENDERER
   * names llvmpipe, softpipe, SWR, OSMesa or GDI Generic), where the
   * default render mode takes the CPU path. The window must have rendered once.
   */
  static bool IsSoftwareRenderer(vtkRenderWindow* window);

  ///@{
  /// Bound on the depth-peeling passes of one frame on the GPU path (default 32).
  vtkSetClampMacro(MaximumNumberOfPasses, int, 1, 1024);
  vtkGetMacro(MaximumNumberOfPasses, int);
  ///@}

  /// The float capture of the path that drew the last frame (see vtkHexahedralVolumeMapper).
  vtkImageData* GetFloatImage() override;

  ///@{
  /**
   * What the last frame did: its depth-peeling passes (the GPU path; 1 on
   * the CPU path), rays that stopped at MaximumStepsPerRay, and the GPU
   * path's uploads and shader builds.
   */
  vtkGetMacro(LastNumberOfPasses, int);
  vtkGetMacro(LastNumberOfTruncatedRays, vtkIdType);
  vtkGetMacro(NumberOfCellUploads, int);
  vtkGetMacro(NumberOfTransferFunctionUploads, int);
  vtkGetMacro(NumberOfShaderBuilds, int);
  ///@}

  /**
   * Cells the GPU path's last frame found invisible (their field range has
   * zero extinction and holds no iso value shown; SkipInvisibleCells): its
   * walk crosses them without integrating, as the CPU path's does.
   */
  vtkGetMacro(LastNumberOfInvisibleCells, vtkIdType);

  /**
   * The most texels the packed `mesh` needs in one texture buffer (its
   * cells' frames and coefficients, or its points), in the given precision. Render() refuses, with an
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

  int RequestedRenderMode = DefaultRenderMode;
  int LastUsedRenderMode = UndefinedRenderMode;
  int MaximumNumberOfPasses = 32;
  vtkIdType MaximumTextureBufferSize = 0;
  int LastNumberOfPasses = 0;
  vtkIdType LastNumberOfTruncatedRays = 0;
  int NumberOfCellUploads = 0;
  int NumberOfTransferFunctionUploads = 0;
  int NumberOfShaderBuilds = 0;
  vtkIdType LastNumberOfInvisibleCells = 0;

private:
  vtkHexahedralRayCastMapper(const vtkHexahedralRayCastMapper&) = delete;
  void operator=(const vtkHexahedralRayCastMapper&) = delete;

  int ComputeRenderMode(vtkRenderer* renderer);
  void RenderOnCPU(vtkRenderer* renderer, vtkVolume* volume);
  void RenderOnGPU(vtkRenderer* renderer, vtkVolume* volume);

  vtkHexahedralReferenceMapper* CPUMapper = nullptr;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif
