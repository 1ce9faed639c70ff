// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralRayCastMapper.h"

#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkDoubleArray.h"
#include "vtkEventForwarderCommand.h"
#include "vtkFloatArray.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkHexahedralImageComposite.h"
#include "vtkHexahedralIsoparametric.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralMeshBuffers.h"
#include "vtkHexahedralRayIntegration.h"
#include "vtkHexahedralTextureBuffer.h"
#include "vtkHexahedralThreads.h"
#include "vtkHexahedralWalk.h"
#include "vtkImageData.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"
#include "vtkOpenGLError.h"
#include "vtkOpenGLFramebufferObject.h"
#include "vtkOpenGLHelper.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkOpenGLVertexArrayObject.h"
#include "vtkPixelBufferObject.h"
#include "vtkPointData.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtk_glew.h"

#include "vtkHexahedralBoundaryVS.h"
#include "vtkHexahedralPrecisionDouble.h"
#include "vtkHexahedralPrecisionSingle.h"
#include "vtkHexahedralRayCastFS.h"
#include "vtkHexahedralIsoparametricGLSL.h"
#include "vtkHexahedralRayIntegrationGLSL.h"
#include "vtkHexahedralTruncatedFS.h"
#include "vtkHexahedralWalkGLSL.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkHexahedralRayCastMapper);

namespace
{
using TextureBuffer = vtkHexahedralTextureBuffer;

// The column-vector matrix m, as vtkShaderProgram::SetUniformMatrix wants it.
void SetMatrixUniform(vtkShaderProgram* program, const char* name, const vtkMatrix4x4* m)
{
  vtkNew<vtkMatrix4x4> transposed;
  vtkMatrix4x4::Transpose(m, transposed);
  program->SetUniformMatrix(name, transposed);
}

// A matrix the ray-cast shader reads in its precision (hrc_mat4).
void SetRealMatrixUniform(vtkShaderProgram* program, const char* name, const vtkMatrix4x4* m, bool fp64)
{
  if (!fp64)
  {
    SetMatrixUniform(program, name, m);
    return;
  }
  double columns[16];
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      columns[4 * j + i] = m->GetElement(i, j);
    }
  }
  glUniformMatrix4dv(glGetUniformLocation(program->GetHandle(), name), 1, GL_FALSE, columns);
}

// A vector the ray-cast shader reads in its precision (hrc_vec3).
void SetRealVectorUniform(vtkShaderProgram* program, const char* name, const double v[3], bool fp64)
{
  if (fp64)
  {
    glUniform3dv(glGetUniformLocation(program->GetHandle(), name), 1, v);
    return;
  }
  const float f[3] = { static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]) };
  program->SetUniform3f(name, f);
}

// The CPU path's error or warning, raised again as this mapper's own (as
// vtkErrorMacro raises one): to the mapper's observers where it has any for
// that event, else to the output window, naming the mapper instead of its
// internal ray caster. An event forwarder would not do: it is the internal
// mapper's observer, so VTK would hand it the message and never print it,
// and a user of a mapper without observers would see nothing.
void RaiseAsOwn(vtkObject* caller, unsigned long event, void* clientData, void* callData)
{
  auto* self = static_cast<vtkObject*>(clientData);
  std::string message = callData ? static_cast<const char*>(callData) : "";
  const std::string from = caller->GetObjectDescription();
  const size_t at = message.find(from);
  if (at != std::string::npos)
  {
    message.replace(at, from.size(), self->GetObjectDescription());
  }
  if (self->HasObserver(event))
  {
    self->InvokeEvent(event, const_cast<char*>(message.c_str()));
  }
  else if (vtkObject::GetGlobalWarningDisplay())
  {
    if (event == vtkCommand::ErrorEvent)
    {
      vtkOutputWindow::GetInstance()->DisplayErrorText(message.c_str());
    }
    else
    {
      vtkOutputWindow::GetInstance()->DisplayWarningText(message.c_str());
    }
  }
}

// What a frame renders: the volume's emission, its iso-surfaces, or both.
struct BlendParts
{
  bool Volume = true;
  bool Surfaces = false;
  int Projection = 0; // +1, -1: maximum or minimum intensity projection instead
  bool SmoothNormals = false; // lit surfaces take the interpolated point gradients
  bool Isoparametric = false; // some cells take VTK's interpolation (ISOPARAMETRIC_FIELD)
};

// Lower-case GL_RENDERER names of software rasterizers.
const char* const SoftwareRenderers[] = { "llvmpipe", "softpipe", "swr", "osmesa", "gdi generic",
  "software rasterizer", "microsoft basic render" };

// Whether the current context can carry an intensity projection from pass
// to pass (HRC_PROJECTION's copy and clear of its targets).
bool HasProjectionSupport()
{
  return (GLEW_VERSION_4_3 || GLEW_ARB_copy_image) && (GLEW_VERSION_4_4 || GLEW_ARB_clear_texture);
}

constexpr int MaximumLights = vtkHexahedralRayIntegration::MaximumShaderLights;

// The entry pass's colour attachment (after the accumulation, the exits and
// the captures, 0 to 3).
constexpr unsigned int EntryTrianglesAttachment = 4;

// A frame's pixel rays: shifted data to world to clip coordinates and back,
// in double, and the rays' near points and spans to the far plane.
struct RayFrame
{
  vtkNew<vtkMatrix4x4> ShiftToWorld, ShiftToClip, ClipToShift;
  // Affine in the pixel's NDC (x, y) (a camera's projection divides by a w
  // that depends on the depth alone): their value at (0, 0) and steps per
  // unit of x and y.
  double NearPoint[3][3], FarSpan[3][3];
};

// The frame's rays for `renderer`'s camera and `volume`'s matrix, in the
// mesh's shifted data coordinates (`shift` added gives data coordinates).
// In double: the shader would cancel catastrophically unprojecting the far
// plane in float when near / far is small.
void MakeRayFrame(vtkRenderer* renderer, vtkVolume* volume, const double shift[3], RayFrame& rays)
{
  rays.ShiftToWorld->DeepCopy(volume->GetMatrix());
  vtkNew<vtkMatrix4x4> translate;
  for (int i = 0; i < 3; ++i)
  {
    translate->SetElement(i, 3, shift[i]);
  }
  vtkMatrix4x4::Multiply4x4(rays.ShiftToWorld, translate, rays.ShiftToWorld);
  vtkMatrix4x4::Multiply4x4(renderer->GetActiveCamera()->GetCompositeProjectionTransformMatrix(
                              renderer->GetTiledAspectRatio(), -1.0, 1.0),
    rays.ShiftToWorld, rays.ShiftToClip);
  vtkMatrix4x4::Invert(rays.ShiftToClip, rays.ClipToShift);
  const auto unproject = [&](double x, double y, double z, double p[3]) {
    double h[4] = { x, y, z, 1.0 };
    rays.ClipToShift->MultiplyPoint(h, h);
    for (int i = 0; i < 3; ++i)
    {
      p[i] = h[i] / h[3];
    }
  };
  double n[3][3], f[3][3];
  const double at[3][2] = { { 0.0, 0.0 }, { 1.0, 0.0 }, { 0.0, 1.0 } };
  for (int k = 0; k < 3; ++k)
  {
    unproject(at[k][0], at[k][1], -1.0, n[k]);
    unproject(at[k][0], at[k][1], 1.0, f[k]);
  }
  for (int i = 0; i < 3; ++i)
  {
    rays.NearPoint[0][i] = n[0][i];
    rays.FarSpan[0][i] = f[0][i] - n[0][i];
    for (int k = 1; k < 3; ++k)
    {
      rays.NearPoint[k][i] = n[k][i] - n[0][i];
      rays.FarSpan[k][i] = (f[k][i] - n[k][i]) - rays.FarSpan[0][i];
    }
  }
}

// The iso-surfaces' uniforms: normals to world space, the material, the lights.
struct SurfaceUniforms
{
  float NormalMatrix[9] = {}; // column-major inverse transpose of the volume matrix's 3x3
  int Shade = 0;
  float Material[4] = {}; // ambient, diffuse, specular, specular power
  int LightCount = 0;
  float LightPosition[MaximumLights][4] = {}, LightDirection[MaximumLights][3] = {},
        LightDiffuse[MaximumLights][3] = {}, LightSpecular[MaximumLights][3] = {},
        LightAttenuation[MaximumLights][3] = {}, LightCone[MaximumLights][2] = {};
};

// What both passes' programs read.
struct PassUniforms
{
  const RayFrame* Rays;
  const SurfaceUniforms* Surfaces; // read where Parts.Surfaces
  BlendParts Parts;
  bool Double;
  float ViewportSize[2]; // the rays' targets
  float StopOpacity;     // 2: never stop
  int MaximumSteps;
  float FieldTolerance; // the isoparametric pieces', in scalar units
  float SettledStep;    // vtkHexahedralIsoparametric::SettledStep of it
  float UnitDistance;   // the scalar opacity unit distance (projections)
};

// The OpenGL state the passes change, restored when this goes out of scope.
struct SavedState
{
  explicit SavedState(vtkOpenGLState* state)
    : Viewport(state)
    , Blend(state)
    , DepthMask(state)
    , DepthFunc(state)
    , ColorMask(state)
    , ClearColor(state)
    , Blending(state, GL_BLEND)
    , DepthTest(state, GL_DEPTH_TEST)
    , Culling(state, GL_CULL_FACE)
    , Scissor(state, GL_SCISSOR_TEST)
    , ScissorBox(state)
  {
  }
  vtkOpenGLState::ScopedglViewport Viewport;
  vtkOpenGLState::ScopedglBlendFuncSeparate Blend;
  vtkOpenGLState::ScopedglDepthMask DepthMask;
  vtkOpenGLState::ScopedglDepthFunc DepthFunc;
  vtkOpenGLState::ScopedglColorMask ColorMask;
  vtkOpenGLState::ScopedglClearColor ClearColor;
  vtkOpenGLState::ScopedglEnableDisable Blending, DepthTest, Culling, Scissor;
  vtkOpenGLState::ScopedglScissor ScissorBox;
};

} // namespace

struct vtkHexahedralRayCastMapper::vtkInternals
{
  vtkHexahedralMesh* Mesh = nullptr; // the mapper's, up to date this frame
  int UploadedPackCount = -1;
  bool UploadedDouble = false;
  vtkOpenGLRenderWindow* Window = nullptr;

  // The packed mesh and the transfer function, as the shader reads them.
  vtkNew<vtkHexahedralMeshBuffers> MeshBuffers;
  TextureBuffer NodeScalars, NodeOptics;
  int NodeCount = 0;
  TextureBuffer IsoValues, IsoOptics;
  int IsoCount = 0;
  // The cells whose field range is invisible and holds no iso value shown
  // (the walk crosses them without integrating), and what for.
  vtkIdType InvisibleCount = 0;    // in this frame (0: the skip is off)
  vtkIdType ClassifiedCount = 0;   // in the flags uploaded
  int InvisiblePackCount = -1;
  int InvisibleUploads = -1; // NumberOfTransferFunctionUploads
  int InvisibleParts = -1;   // 1: volume, 2: surfaces
  // The isoparametric cells uploaded, and at which difference (-1: none since the mesh was uploaded).
  double IsoparametricDifference = -1.0;
  vtkIdType IsoparametricCount = 0;
  vtkHexahedralRayIntegration::TransferFunctionTable Table;
  std::vector<double> IsoTable; // the iso values, sorted
  vtkVolumeProperty* UploadedProperty = nullptr;
  vtkMTimeType UploadedPropertyTime = 0;

  // The entry pass draws the boundary triangles; the integration pass
  // covers the targets (the same fragment shader, HRC_ENTRY_PASS or not).
  vtkOpenGLHelper EntryPass;
  vtkOpenGLQuadHelper* IntegrationPass = nullptr;
  std::string ShaderKey;
  vtkOpenGLQuadHelper* Composite = nullptr;
  vtkOpenGLQuadHelper* Truncated = nullptr;

  // Render targets: accumulated RGBA, the exits of the last two passes,
  // the entry depth of a pass and the boundary triangle it kept, and a copy
  // of the scene's depth.
  vtkNew<vtkOpenGLFramebufferObject> Framebuffer;
  vtkNew<vtkOpenGLFramebufferObject> SceneFramebuffer;
  vtkNew<vtkTextureObject> Accumulation;
  vtkNew<vtkTextureObject> Exits[2];
  vtkNew<vtkTextureObject> EntryDepth;
  vtkNew<vtkTextureObject> EntryTriangles;
  vtkNew<vtkTextureObject> SceneDepth;
  int DrawBuffers = 2; // the integration pass's, from the accumulation on
  // The first surface crossing of each ray, for CaptureFloatImage: its
  // normal and its t, each with a coverage flag in alpha.
  vtkNew<vtkTextureObject> SurfaceNormals;
  vtkNew<vtkTextureObject> SurfaceDepths;
  // Maximum or minimum intensity projection: the extreme so far (value, t in
  // two floats, hit), written by each pass from the one before.
  vtkNew<vtkTextureObject> Projections[2];
  int Size[2] = { 0, 0 };
  int SceneDepthFormat = -1;
  GLuint Query = 0;
  std::vector<float> ExitTs; // the first channel of an exits target, read back

  vtkImageData* FloatImage = nullptr; // the mapper's

  // The packed mesh into the buffers; every cell visible until classified.
  void UploadMesh(vtkHexahedralRayCastMapper* self, bool fp64)
  {
    if (!this->MeshBuffers->Upload(this->Window, this->Mesh, fp64))
    {
      vtkErrorWithObjectMacro(self, << "Could not upload the packed mesh ("
                                    << this->Mesh->GetNumberOfCells()
                                    << " cells); it may exceed the texture buffer size.");
    }
    this->InvisiblePackCount = -1;
    this->ClassifiedCount = 0;
    this->IsoparametricDifference = -1.0;
    ++self->NumberOfCellUploads;
  }

  void UploadTransferFunction(
    vtkHexahedralRayCastMapper* self, vtkVolumeProperty* property, bool fp64)
  {
    const vtkHexahedralRayIntegration::TransferFunctionTable table =
      vtkHexahedralRayIntegration::MakeTransferFunctionTable(property);
    std::vector<double> optics;
    for (int i = 0; i < table.Size(); ++i)
    {
      for (int c = 0; c < 3; ++c)
      {
        optics.push_back(table.Color[i][c]);
      }
      optics.push_back(table.Extinction[i]);
    }
    this->Table = table;
    this->NodeScalars.UploadReal(this->Window, table.Scalar, fp64);
    this->NodeOptics.UploadReal(this->Window, optics, fp64);
    this->NodeCount = table.Size();
    const vtkHexahedralRayIntegration::IsoSurfaceTable iso =
      vtkHexahedralRayIntegration::MakeIsoSurfaceTable(property);
    std::vector<float> isoOptics;
    for (int i = 0; i < iso.Size(); ++i)
    {
      isoOptics.insert(isoOptics.end(), { static_cast<float>(iso.Color[i].r),
        static_cast<float>(iso.Color[i].g), static_cast<float>(iso.Color[i].b),
        static_cast<float>(iso.Opacity[i]) });
    }
    this->IsoTable = iso.Value;
    this->IsoValues.UploadReal(this->Window, iso.Value, fp64);
    this->IsoOptics.Upload(this->Window, isoOptics, 4, VTK_FLOAT);
    this->IsoCount = iso.Size();
    this->UploadedProperty = property;
    this->UploadedPropertyTime = property->GetMTime();
    ++self->NumberOfTransferFunctionUploads;
  }

  // The invisible-cell flags of the frame's parts, classified again when the
  // mesh or the transfer function was uploaded since or the parts changed
  // (the C++ path's rule, IsInvisibleCell).
  void UploadInvisibleCells(vtkHexahedralRayCastMapper* self, const BlendParts& parts)
  {
    const int partsKey = (parts.Volume ? 1 : 0) + (parts.Surfaces ? 2 : 0);
    if (this->InvisiblePackCount == this->Mesh->GetPackCount() &&
      this->InvisibleUploads == self->NumberOfTransferFunctionUploads &&
      this->InvisibleParts == partsKey)
    {
      return;
    }
    const vtkIdType n = this->Mesh->GetNumberOfCells();
    const float* ranges = this->Mesh->GetCellScalarRanges();
    std::vector<unsigned char> invisible(n, 0);
    const std::vector<double> shown = parts.Surfaces ? this->IsoTable : std::vector<double>();
    vtkHexahedralThreads::For(0, n, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType c = begin; c < end; ++c)
      {
        invisible[c] = vtkHexahedralRayIntegration::IsInvisibleCell(
                         ranges[2 * c], ranges[2 * c + 1], this->Table, parts.Volume, shown)
          ? 1
          : 0;
      }
    });
    this->ClassifiedCount = std::count(invisible.begin(), invisible.end(), 1);
    this->MeshBuffers->UploadInvisibleCells(this->Mesh, invisible);
    this->InvisiblePackCount = this->Mesh->GetPackCount();
    this->InvisibleUploads = self->NumberOfTransferFunctionUploads;
    this->InvisibleParts = partsKey;
  }

  // The #defines of the features the frame uses: the shaders' variant, so
  // that each is built only with the code it needs.
  std::string VariantDefines(const BlendParts& parts, bool capture) const
  {
    std::string variant;
    if (this->InvisibleCount > 0)
    {
      variant += "#define HRC_SKIP_INVISIBLE\n";
    }
    if (this->Mesh->GetCoefficientFrame() == vtkHexahedralMesh::GLOBAL_FRAME)
    {
      variant += "#define HRC_GLOBAL_FRAME\n";
    }
    if (parts.Projection != 0)
    {
      variant += "#define HRC_PROJECTION " + std::to_string(parts.Projection) + "\n";
    }
    if (parts.Surfaces)
    {
      variant += "#define HRC_ISOSURFACES\n";
      variant += parts.Volume ? "" : "#define HRC_SURFACES_ONLY\n";
      variant += capture ? "#define HRC_CAPTURE_SURFACES\n" : "";
      variant += this->Mesh->GetCellData() ? "#define HRC_CELL_DATA\n" : "";
      variant += parts.SmoothNormals ? "#define HRC_SMOOTH_NORMALS\n" : "";
    }
    if (parts.Isoparametric)
    {
      variant += "#define HRC_ISOPARAMETRIC\n";
    }
    if (vtkHexahedralRayCastMapper::IsSoftwareRenderer(this->Window))
    {
      // llvmpipe's loop budget (vtkHexahedralRayCastFS.glsl): 65,535
      // iterations for the 8 pixels it shades together, whose loops run
      // while any of them is in one; a ray counts its own, so it stops at an
      // eighth of that (the isoparametric field's iterations count 8 each,
      // vtkHexahedralIsoparametric.glsl). That count misses many of the
      // loops' iterations (down a column of cells llvmpipe ends the walk
      // after 500 to 600 cells, before the count reaches its budget), so a
      // pass also walks at most 256 cells of a ray, and the next pass goes
      // on from there.
      variant += "#define HRC_LOOP_BUDGET 8000\n#define HRC_PASS_CELLS 256\n";
    }
    return variant;
  }

  // The ray-cast fragment shader of one pass, its tags replaced: the
  // extensions, the declarations (precision, constants, variant, pass), the
  // integration kernels, the mesh's accessors with the walk, and the
  // isoparametric field. False if a tag is missing.
  static bool ReplaceShaderValues(
    std::string& fs, const std::string& declarations, bool fp64Extension, bool entryPass)
  {
    // The extension must directly follow the #version line.
    bool ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Extensions",
      std::string(fp64Extension ? "#extension GL_ARB_gpu_shader_fp64 : enable\n" : "") +
        "#extension GL_ARB_gpu_shader5 : enable");
    ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Dec",
           declarations + (entryPass ? "#define HRC_ENTRY_PASS\n" : "")) &&
      ok;
    ok = vtkShaderProgram::Substitute(
           fs, "//VTK::HexRayCast::Kernels", vtkHexahedralRayIntegrationGLSL) &&
      ok;
    ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Walk",
           vtkHexahedralMeshBuffers::GetShaderDeclarations() + vtkHexahedralWalk::TablesGLSL() +
             vtkHexahedralWalkGLSL) &&
      ok;
    ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Isoparametric",
           vtkHexahedralIsoparametric::ConstantsGLSL() + vtkHexahedralIsoparametricGLSL) &&
      ok;
    return ok;
  }

  // The entry and integration passes' programs for the frame's variant,
  // built only when it changes.
  bool ReadyPrograms(vtkHexahedralRayCastMapper* self, const BlendParts& parts,
    bool capture)
  {
    const int maximumGaussPoints = 8; // the shader's rules
    const int n = std::min(self->GetNumberOfGaussPoints(), maximumGaussPoints);
    const bool fp64 = self->GetUseDoublePrecision();
    const std::string variant = this->VariantDefines(parts, capture);
    const std::string key = std::to_string(n) + (fp64 ? "d" : "f") + variant;
    if (key == this->ShaderKey && this->EntryPass.Program && this->IntegrationPass &&
      this->IntegrationPass->Program)
    {
      return true;
    }
    // The walk's side products in double where the card has it, so that
    // single precision decides them exactly (vtkHexahedralWalk.h).
    const bool exactSides = GLEW_ARB_gpu_shader_fp64 != 0;
    std::string declarations =
      fp64 ? vtkHexahedralPrecisionDouble : vtkHexahedralPrecisionSingle;
    declarations += exactSides ? "#define HRC_EXACT_SIDES\n" : "";
    declarations += vtkHexahedralRayIntegration::GaussLegendreGLSL(n, fp64);
    declarations += vtkHexahedralRayIntegration::SharedConstantsGLSL();
    declarations += variant;
    for (int entry = 0; entry < 2; ++entry)
    {
      std::string fs = vtkHexahedralRayCastFS;
      if (!ReplaceShaderValues(fs, declarations, fp64 || exactSides, entry != 0))
      {
        vtkErrorWithObjectMacro(self, << "The ray-cast shader lacks one of its tags.");
        return false;
      }
      vtkShaderProgram* program = nullptr;
      if (entry)
      {
        program = this->EntryPass.Program = this->Window->GetShaderCache()->ReadyShaderProgram(
          vtkHexahedralBoundaryVS, fs.c_str(), "");
        this->EntryPass.VAO->ShaderProgramChanged();
        this->EntryPass.ShaderSourceTime.Modified();
      }
      else
      {
        delete this->IntegrationPass;
        this->IntegrationPass = new vtkOpenGLQuadHelper(this->Window, nullptr, fs.c_str(), "");
        program = this->IntegrationPass->Program;
      }
      if (!program)
      {
        vtkErrorWithObjectMacro(self, << "The ray-cast shader did not compile.");
        return false;
      }
    }
    this->ShaderKey = key;
    ++self->NumberOfShaderBuilds;
    return true;
  }

  void ReadyTargets(int width, int height)
  {
    if (this->Size[0] == width && this->Size[1] == height && this->Accumulation->GetHandle())
    {
      return;
    }
    for (vtkTextureObject* texture :
      { this->Accumulation.Get(), this->Exits[0].Get(), this->Exits[1].Get() })
    {
      texture->SetContext(this->Window);
      texture->ReleaseGraphicsResources(this->Window);
      texture->SetMinificationFilter(vtkTextureObject::Nearest);
      texture->SetMagnificationFilter(vtkTextureObject::Nearest);
    }
    this->Accumulation->Allocate2D(width, height, 4, VTK_FLOAT);
    this->Exits[0]->Allocate2D(width, height, 4, VTK_FLOAT); // hrcExitRecord
    this->Exits[1]->Allocate2D(width, height, 4, VTK_FLOAT);
    this->EntryDepth->SetContext(this->Window);
    this->EntryDepth->ReleaseGraphicsResources(this->Window);
    this->EntryDepth->AllocateDepth(width, height, vtkTextureObject::Float32);
    this->EntryTriangles->SetContext(this->Window);
    this->EntryTriangles->ReleaseGraphicsResources(this->Window);
    this->EntryTriangles->SetMinificationFilter(vtkTextureObject::Nearest);
    this->EntryTriangles->SetMagnificationFilter(vtkTextureObject::Nearest);
    this->EntryTriangles->Allocate2D(width, height, 2, VTK_FLOAT); // hrcEntryTriangleRecord
    this->Framebuffer->SetContext(this->Window);
    this->Framebuffer->SaveCurrentBindingsAndBuffers();
    this->Framebuffer->Bind();
    this->Framebuffer->RemoveColorAttachments(2);
    this->Framebuffer->RemoveDepthAttachment();
    this->Framebuffer->AddColorAttachment(0, this->Accumulation);
    this->Framebuffer->AddColorAttachment(1, this->Exits[0]);
    this->Framebuffer->AddDepthAttachment(this->EntryDepth);
    this->Framebuffer->RestorePreviousBindingsAndBuffers();
    for (vtkTextureObject* texture : { this->SurfaceNormals.Get(), this->SurfaceDepths.Get(),
           this->Projections[0].Get(), this->Projections[1].Get() })
    {
      texture->ReleaseGraphicsResources(this->Window);
    }
    this->Size[0] = width;
    this->Size[1] = height;
    this->SceneDepthFormat = -1;
  }

  // The surface-capture targets, allocated on first use at the targets' size.
  void ReadySurfaceTargets()
  {
    for (vtkTextureObject* texture : { this->SurfaceNormals.Get(), this->SurfaceDepths.Get() })
    {
      if (!texture->GetHandle())
      {
        texture->SetContext(this->Window);
        texture->SetMinificationFilter(vtkTextureObject::Nearest);
        texture->SetMagnificationFilter(vtkTextureObject::Nearest);
        texture->Allocate2D(this->Size[0], this->Size[1], 4, VTK_FLOAT);
      }
    }
  }

  // The projection's targets, allocated on first use at the targets' size,
  // and both cleared (no extreme yet).
  void ReadyProjectionTargets()
  {
    const float none[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
    for (vtkTextureObject* texture : { this->Projections[0].Get(), this->Projections[1].Get() })
    {
      if (!texture->GetHandle())
      {
        texture->SetContext(this->Window);
        texture->SetMinificationFilter(vtkTextureObject::Nearest);
        texture->SetMagnificationFilter(vtkTextureObject::Nearest);
        texture->Allocate2D(this->Size[0], this->Size[1], 4, VTK_FLOAT);
      }
      glClearTexImage(texture->GetHandle(), 0, GL_RGBA, GL_FLOAT, none);
    }
  }

  // "ProjectedScalar" and "ProjectedDepth" (-1 where a ray met no cell) into
  // FloatImage from the projection's last target.
  void DownloadProjectionCapture(int width, int height, vtkTextureObject* projection)
  {
    const vtkIdType n = static_cast<vtkIdType>(width) * height;
    vtkNew<vtkFloatArray> scalar;
    vtkNew<vtkDoubleArray> depth;
    scalar->SetName("ProjectedScalar");
    scalar->SetNumberOfTuples(n);
    depth->SetName("ProjectedDepth");
    depth->SetNumberOfTuples(n);
    vtkPixelBufferObject* pixels = projection->Download();
    const float* v = static_cast<const float*>(pixels->MapPackedBuffer());
    for (vtkIdType i = 0; i < n; ++i)
    {
      const bool hit = v[4 * i + 3] > 0.5f;
      scalar->SetValue(i, hit ? v[4 * i] : 0.0f);
      depth->SetValue(i, hit ? static_cast<double>(v[4 * i + 1]) + v[4 * i + 2] : -1.0);
    }
    pixels->UnmapPackedBuffer();
    pixels->Delete();
    this->FloatImage->GetPointData()->AddArray(scalar);
    this->FloatImage->GetPointData()->AddArray(depth);
  }

  // "SurfaceDepth" (-1 where a ray crossed none) and "SurfaceNormal" into
  // FloatImage from the capture targets.
  void DownloadSurfaceCapture(int width, int height)
  {
    const vtkIdType n = static_cast<vtkIdType>(width) * height;
    vtkNew<vtkDoubleArray> depth;
    vtkNew<vtkFloatArray> normal;
    depth->SetName("SurfaceDepth");
    depth->SetNumberOfTuples(n);
    normal->SetName("SurfaceNormal");
    normal->SetNumberOfComponents(3);
    normal->SetNumberOfTuples(n);
    vtkPixelBufferObject* normals = this->SurfaceNormals->Download();
    vtkPixelBufferObject* depths = this->SurfaceDepths->Download();
    const float* nv = static_cast<const float*>(normals->MapPackedBuffer());
    const float* dv = static_cast<const float*>(depths->MapPackedBuffer());
    for (vtkIdType i = 0; i < n; ++i)
    {
      const bool hit = dv[4 * i + 3] > 0.5f;
      depth->SetValue(i, hit ? static_cast<double>(dv[4 * i]) + dv[4 * i + 1] : -1.0);
      normal->SetTypedTuple(i, nv + 4 * i);
    }
    normals->UnmapPackedBuffer();
    depths->UnmapPackedBuffer();
    normals->Delete();
    depths->Delete();
    this->FloatImage->GetPointData()->AddArray(depth);
    this->FloatImage->GetPointData()->AddArray(normal);
  }

  // Copies the scene's depth (the opaque geometry drawn so far) into SceneDepth.
  void CaptureSceneDepth(vtkRenderer* renderer, int width, int height)
  {
    GLint depthBits = 0, stencilBits = 0, type = GL_UNSIGNED_NORMALIZED;
    glGetFramebufferAttachmentParameteriv(
      GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depthBits);
    glGetFramebufferAttachmentParameteriv(GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT,
      GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE, &stencilBits);
    glGetFramebufferAttachmentParameteriv(GL_READ_FRAMEBUFFER, GL_DEPTH_ATTACHMENT,
      GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE, &type);
    // vtkTextureObject's depth formats, and one more for a packed depth and
    // stencil target (AllocateDepthStencil has no format of its own).
    constexpr int DepthStencil = vtkTextureObject::NumberOfDepthFormats;
    const int format = stencilBits > 0 ? DepthStencil
      : type == GL_FLOAT              ? vtkTextureObject::Float32
      : depthBits == 24               ? vtkTextureObject::Fixed24
      : depthBits == 16               ? vtkTextureObject::Fixed16
                                      : vtkTextureObject::Fixed32;
    if (format != this->SceneDepthFormat)
    {
      this->SceneDepth->SetContext(this->Window);
      this->SceneDepth->ReleaseGraphicsResources(this->Window);
      if (format == DepthStencil)
      {
        this->SceneDepth->AllocateDepthStencil(width, height);
      }
      else
      {
        this->SceneDepth->AllocateDepth(width, height, format);
      }
      this->SceneDepth->SetMinificationFilter(vtkTextureObject::Nearest);
      this->SceneDepth->SetMagnificationFilter(vtkTextureObject::Nearest);
      this->SceneFramebuffer->SetContext(this->Window);
      this->SceneFramebuffer->SaveCurrentBindingsAndBuffers();
      this->SceneFramebuffer->Bind();
      this->SceneFramebuffer->RemoveDepthAttachment();
      this->SceneFramebuffer->AddDepthAttachment(this->SceneDepth);
      this->SceneFramebuffer->RestorePreviousBindingsAndBuffers();
      this->SceneDepthFormat = format;
    }
    // The tile's depth, one value per ray (width x height may be fewer than its pixels).
    int w, h, x, y;
    renderer->GetTiledSizeAndOrigin(&w, &h, &x, &y);
    this->SceneFramebuffer->SaveCurrentBindingsAndBuffers(GL_DRAW_FRAMEBUFFER);
    this->SceneFramebuffer->Bind(GL_DRAW_FRAMEBUFFER);
    this->Window->GetState()->vtkglBlitFramebuffer(
      x, y, x + w, y + h, 0, 0, width, height, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    this->SceneFramebuffer->RestorePreviousBindingsAndBuffers(GL_DRAW_FRAMEBUFFER);
  }

  GLuint CountSamples(bool begin)
  {
    if (begin)
    {
      if (!this->Query)
      {
        glGenQueries(1, &this->Query);
      }
      glBeginQuery(GL_SAMPLES_PASSED, this->Query);
      return 0;
    }
    glEndQuery(GL_SAMPLES_PASSED);
    GLuint samples = 0;
    glGetQueryObjectuiv(this->Query, GL_QUERY_RESULT, &samples);
    return samples;
  }

  // The window this frame draws into; what was uploaded to another is released.
  void UseWindow(vtkOpenGLRenderWindow* window)
  {
    if (this->Window && this->Window != window)
    {
      this->Release(this->Window);
    }
    this->Window = window;
  }

  // Whether the mesh fits the largest texture buffer this OpenGL (or
  // MaximumTextureBufferSize) allows; an error and an empty capture if not.
  bool FitsTextureBuffers(vtkHexahedralRayCastMapper* self, bool fp64)
  {
    GLint contextTexels = 0;
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &contextTexels);
    const vtkIdType cap = self->MaximumTextureBufferSize;
    const bool capped = cap > 0 && cap < contextTexels;
    const vtkIdType maximumTexels = capped ? cap : contextTexels;
    const vtkIdType needed = vtkHexahedralRayCastMapper::GetLargestTextureBuffer(this->Mesh, fp64);
    if (needed <= maximumTexels)
    {
      return true;
    }
    vtkErrorWithObjectMacro(self, << "The mesh (" << this->Mesh->GetNumberOfCells()
                  << " cells) needs " << needed << " texels in one texture buffer, more than "
                  << (capped ? "MaximumTextureBufferSize" : "this OpenGL's GL_MAX_TEXTURE_BUFFER_SIZE")
                  << " of " << maximumTexels << "; it is not rendered."
                  << (fp64 ? " Single precision needs half as many." : ""));
    this->FloatImage->Initialize();
    return false;
  }

  // The mesh and the transfer function into their buffers, where either
  // (or the precision) changed since they were uploaded.
  void UploadScene(vtkHexahedralRayCastMapper* self, vtkVolumeProperty* property, bool fp64)
  {
    if (this->UploadedPackCount != this->Mesh->GetPackCount() || this->UploadedDouble != fp64)
    {
      this->UploadMesh(self, fp64);
      this->UploadedPackCount = this->Mesh->GetPackCount();
    }
    if (this->UploadedProperty != property ||
      this->UploadedPropertyTime != property->GetMTime() || this->UploadedDouble != fp64)
    {
      this->UploadTransferFunction(self, property, fp64);
    }
    this->UploadedDouble = fp64;
  }

  // The isoparametric field's cells (parts.Isoparametric): those whose VTK
  // interpolation is further than half the tolerance from their fitted
  // field, as on the CPU path (a constant field per cell has none); counted
  // and uploaded when the mesh or the tolerance changes, not every frame.
  bool ReadyIsoparametricCells(vtkHexahedralRayCastMapper* self, BlendParts& parts)
  {
    parts.Isoparametric = false;
    if (self->FieldModel != ISOPARAMETRIC_FIELD || this->Mesh->GetCellData() ||
      this->Mesh->GetNumberOfIsoparametricCells() == 0)
    {
      return true;
    }
    const double difference = 0.5 * self->GetFieldToleranceInScalarUnits(false);
    if (difference != this->IsoparametricDifference)
    {
      this->IsoparametricCount = this->Mesh->GetNumberOfCellsWhereModelsDiffer(difference);
      if (this->IsoparametricCount > 0 &&
        !this->MeshBuffers->UploadIsoparametricCells(this->Mesh, difference))
      {
        vtkErrorWithObjectMacro(
          self, << "The cells of the isoparametric field model could not be uploaded.");
        return false;
      }
      this->IsoparametricDifference = difference;
    }
    parts.Isoparametric = this->IsoparametricCount > 0;
    return true;
  }

  // What the frame draws (`parts`), with the buffers its variant reads
  // uploaded and its invisible cells classified; false, with an error where
  // it cannot be drawn here, if there is nothing to draw.
  bool ReadyParts(vtkHexahedralRayCastMapper* self, vtkVolumeProperty* property, BlendParts& parts)
  {
    self->GetBlendParts(parts.Volume, parts.Surfaces);
    parts.Surfaces = parts.Surfaces && this->IsoCount > 0;
    parts.Projection = self->GetProjection();
    if (!this->ReadyIsoparametricCells(self, parts))
    {
      return false;
    }
    if (parts.Projection != 0 && !HasProjectionSupport())
    {
      vtkErrorWithObjectMacro(self, << "Maximum and minimum intensity projection on the GPU path "
                                       "need OpenGL 4.3 and 4.4 (or GL_ARB_copy_image and "
                                       "GL_ARB_clear_texture); use the CPU path.");
      return false;
    }
    parts.SmoothNormals = parts.Surfaces && property->GetShade(0) &&
      self->SurfaceNormalMode == SMOOTH_NORMALS && !this->Mesh->GetCellData();
    if (parts.SmoothNormals && this->MeshBuffers->GetUploadedGradientBytes() == 0 &&
      !this->MeshBuffers->UploadPointGradients(this->Mesh))
    {
      vtkErrorWithObjectMacro(self, << "The point gradients of smooth normals could not be uploaded.");
      return false;
    }
    this->InvisibleCount = 0;
    if (self->SkipInvisibleCells && parts.Projection == 0) // a projection reaches every cell
    {
      this->UploadInvisibleCells(self, parts);
      this->InvisibleCount = this->ClassifiedCount;
    }
    self->LastNumberOfInvisibleCells = this->InvisibleCount;
    const bool drawn = parts.Volume || parts.Surfaces || parts.Projection != 0;
    const bool tabled = parts.Volume || parts.Projection != 0; // needs the transfer function's nodes
    return this->MeshBuffers->GetNumberOfBoundaryTriangles() > 0 && drawn &&
      !(tabled && this->NodeCount == 0);
  }

  // The passes' targets bound and cleared: the accumulation, the exits, and
  // the first surface crossings or the projection's extremes where captured.
  void BindTargets(const BlendParts& parts, bool captureSurfaces, int width, int height)
  {
    vtkOpenGLState* state = this->Window->GetState();
    // The renderer's scissor box is in window coordinates; the passes draw
    // into their own targets from (0, 0).
    state->vtkglDisable(GL_SCISSOR_TEST);
    this->Framebuffer->SaveCurrentBindingsAndBuffers();
    this->Framebuffer->Bind();
    this->Framebuffer->AddColorAttachment(1, this->Exits[1]);
    if (captureSurfaces)
    {
      this->ReadySurfaceTargets();
      this->Framebuffer->AddColorAttachment(2, this->SurfaceNormals);
      this->Framebuffer->AddColorAttachment(3, this->SurfaceDepths);
      this->DrawBuffers = 4;
      this->Framebuffer->ActivateDrawBuffers(this->DrawBuffers);
      const float none[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
      glClearBufferfv(GL_COLOR, 2, none);
      glClearBufferfv(GL_COLOR, 3, none);
    }
    else if (parts.Projection != 0)
    {
      this->ReadyProjectionTargets();
      this->Framebuffer->AddColorAttachment(2, this->Projections[1]);
      this->DrawBuffers = 3;
      this->Framebuffer->ActivateDrawBuffers(this->DrawBuffers);
    }
    else
    {
      this->DrawBuffers = 2;
      this->Framebuffer->ActivateDrawBuffers(this->DrawBuffers);
    }
    state->vtkglViewport(0, 0, width, height);
    state->vtkglDisable(GL_CULL_FACE);
    state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    state->vtkglClearColor(0.0, 0.0, 0.0, 0.0);
    state->vtkglClear(GL_COLOR_BUFFER_BIT);
  }

  // The iso-surfaces' uniforms: normals to world space, the material and
  // the renderer's lights (the first MaximumLights, with a warning).
  void MakeSurfaceUniforms(vtkHexahedralRayCastMapper* self, vtkRenderer* renderer,
    vtkVolume* volume, SurfaceUniforms& u)
  {
    vtkNew<vtkMatrix4x4> normalToWorld;
    vtkMatrix4x4::Invert(volume->GetMatrix(), normalToWorld);
    for (int i = 0; i < 3; ++i) // column-major inverse transpose of the matrix's 3x3
    {
      for (int j = 0; j < 3; ++j)
      {
        u.NormalMatrix[3 * i + j] = static_cast<float>(normalToWorld->GetElement(i, j));
      }
    }
    double viewDirection[3];
    renderer->GetActiveCamera()->GetDirectionOfProjection(viewDirection);
    const vtkHexahedralRayIntegration::SurfaceLighting lighting =
      vtkHexahedralRayIntegration::MakeSurfaceLighting(
        volume->GetProperty(), vtkHexahedralRayIntegration::CollectLights(renderer, viewDirection));
    const int count = static_cast<int>(lighting.Lights.size());
    u.LightCount = std::min(count, MaximumLights);
    if (lighting.Shade && count > MaximumLights)
    {
      vtkWarningWithObjectMacro(self, << "Iso-surfaces are lit by the first " << MaximumLights
                                      << " of " << count << " lights.");
    }
    for (int i = 0; i < u.LightCount; ++i)
    {
      const vtkHexahedralRayIntegration::SurfaceLight& l = lighting.Lights[i];
      for (int c = 0; c < 3; ++c)
      {
        u.LightPosition[i][c] = static_cast<float>(l.Position[c]);
        u.LightDirection[i][c] = static_cast<float>(l.Direction[c]);
        u.LightDiffuse[i][c] = static_cast<float>(l.Diffuse[c]);
        u.LightSpecular[i][c] = static_cast<float>(l.Specular[c]);
        u.LightAttenuation[i][c] = static_cast<float>(l.Attenuation[c]);
      }
      u.LightPosition[i][3] = l.Positional ? 1.0f : 0.0f;
      u.LightCone[i][0] = static_cast<float>(l.ConeCosine);
      u.LightCone[i][1] = static_cast<float>(l.Exponent);
    }
    u.Shade = lighting.Shade ? 1 : 0;
    u.Material[0] = static_cast<float>(lighting.Ambient);
    u.Material[1] = static_cast<float>(lighting.Diffuse);
    u.Material[2] = static_cast<float>(lighting.Specular);
    u.Material[3] = static_cast<float>(lighting.SpecularPower);
  }

  // The uniforms and textures both passes read (the entry pass uses some).
  void SetPassUniforms(vtkShaderProgram* program, const PassUniforms& u)
  {
    const RayFrame& rays = *u.Rays;
    SetMatrixUniform(program, "MCDCMatrix", rays.ShiftToClip);
    SetRealMatrixUniform(program, "DCMCMatrix", rays.ClipToShift, u.Double);
    for (int k = 0; k < 3; ++k)
    {
      const std::string index = "[" + std::to_string(k) + "]";
      SetRealVectorUniform(program, ("nearPoint" + index).c_str(), rays.NearPoint[k], u.Double);
      SetRealVectorUniform(program, ("farSpan" + index).c_str(), rays.FarSpan[k], u.Double);
    }
    SetRealMatrixUniform(program, "MCWCMatrix", rays.ShiftToWorld, u.Double);
    program->SetUniform2f("viewportSize", u.ViewportSize);
    program->SetUniformf("stopOpacity", u.StopOpacity);
    program->SetUniformi("maximumSteps", u.MaximumSteps);
    program->SetUniformi("nodeCount", this->NodeCount);
    if (u.Parts.Isoparametric)
    {
      program->SetUniformf("fieldTolerance", u.FieldTolerance);
      program->SetUniformf("isoSettledStep", u.SettledStep);
    }
    if (u.Parts.Projection != 0)
    {
      program->SetUniformf("unitDistance", u.UnitDistance);
    }
    this->MeshBuffers->Bind(program);
    if (this->Mesh->GetCoefficientFrame() == vtkHexahedralMesh::GLOBAL_FRAME)
    {
      const double* shift = this->Mesh->GetShift();
      const double origin[3] = { -shift[0], -shift[1], -shift[2] };
      SetRealVectorUniform(program, "globalOrigin", origin, u.Double);
    }
    for (const auto& b : { std::make_pair("nodeScalars", &this->NodeScalars),
           std::make_pair("nodeOptics", &this->NodeOptics) })
    {
      b.second->Texture->Activate();
      program->SetUniformi(b.first, b.second->Texture->GetTextureUnit());
    }
    this->SceneDepth->Activate();
    program->SetUniformi("sceneDepth", this->SceneDepth->GetTextureUnit());
    if (!u.Parts.Surfaces)
    {
      return;
    }
    const SurfaceUniforms& s = *u.Surfaces;
    program->SetUniformi("isoCount", this->IsoCount);
    program->SetUniformMatrix3x3("normalMatrix", const_cast<float*>(s.NormalMatrix));
    program->SetUniformi("shade", s.Shade);
    program->SetUniform4f("material", s.Material);
    program->SetUniformi("lightCount", s.LightCount);
    program->SetUniform4fv("lightPosition", MaximumLights, s.LightPosition);
    program->SetUniform3fv("lightDirection", MaximumLights, s.LightDirection);
    program->SetUniform3fv("lightDiffuse", MaximumLights, s.LightDiffuse);
    program->SetUniform3fv("lightSpecular", MaximumLights, s.LightSpecular);
    program->SetUniform3fv("lightAttenuation", MaximumLights, s.LightAttenuation);
    program->SetUniform2fv("lightCone", MaximumLights, s.LightCone);
    for (const auto& b : { std::make_pair("isoValues", &this->IsoValues),
           std::make_pair("isoOptics", &this->IsoOptics) })
    {
      b.second->Texture->Activate();
      program->SetUniformi(b.first, b.second->Texture->GetTextureUnit());
    }
  }

  // Deactivates what SetPassUniforms activated.
  void UnsetPassUniforms(const PassUniforms& u)
  {
    this->MeshBuffers->Unbind();
    for (TextureBuffer* b : { &this->NodeScalars, &this->NodeOptics })
    {
      b->Texture->Deactivate();
    }
    this->SceneDepth->Deactivate();
    if (u.Parts.Surfaces)
    {
      this->IsoValues.Texture->Deactivate();
      this->IsoOptics.Texture->Deactivate();
    }
  }

  // Entry: the nearest boundary entry behind each ray's previous exit (in
  // Exits[read]) into EntryDepth, and its triangle into EntryTriangles (its
  // only draw buffer, cleared to -1: none); returns how many fragments
  // entered.
  GLuint RunEntryPass(const PassUniforms& u, int pass, int read, const int box[4])
  {
    vtkOpenGLState* state = this->Window->GetState();
    this->Framebuffer->AddColorAttachment(EntryTrianglesAttachment, this->EntryTriangles);
    unsigned int entryBuffer = EntryTrianglesAttachment;
    this->Framebuffer->ActivateDrawBuffers(&entryBuffer, 1);
    state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    const float none[4] = { -1.0f, -1.0f, -1.0f, -1.0f };
    glClearBufferfv(GL_COLOR, 0, none);
    state->vtkglEnable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_TRUE);
    state->vtkglDepthFunc(GL_LESS);
    state->vtkglClearDepth(1.0);
    state->vtkglClear(GL_DEPTH_BUFFER_BIT);
    state->vtkglDisable(GL_BLEND);
    this->MeshBuffers->BindBoundary(this->EntryPass);
    this->SetPassUniforms(this->EntryPass.Program, u);
    this->EntryPass.Program->SetUniformi("firstPass", pass == 0 ? 1 : 0);
    this->Exits[read]->Activate();
    this->EntryPass.Program->SetUniformi("previousExits", this->Exits[read]->GetTextureUnit());
    this->CountSamples(true);
    state->vtkglEnable(GL_SCISSOR_TEST); // after the clears, which it would bound too
    state->vtkglScissor(box[0], box[1], box[2], box[3]);
    this->MeshBuffers->DrawBoundary(this->EntryPass);
    state->vtkglDisable(GL_SCISSOR_TEST);
    const GLuint entering = this->CountSamples(false);
    this->Exits[read]->Deactivate();
    this->UnsetPassUniforms(u);
    this->Framebuffer->RemoveColorAttachment(EntryTrianglesAttachment);
    this->Framebuffer->ActivateDrawBuffers(this->DrawBuffers);
    return entering;
  }

  // Integration: walk from those entries; blend front to back into the
  // accumulation, write the exits (not blended) for the next pass. It
  // covers the targets and each pixel walks from the triangle in
  // EntryTriangles: drawn over the boundary triangles instead, a block of
  // pixels that the rasteriser shades together would hold only the pixels
  // that entered through one triangle (llvmpipe: 8 pixels in its vectors;
  // a GPU's warps, quads), and the others' lanes would wait.
  void RunIntegrationPass(const PassUniforms& u, int pass, int read)
  {
    vtkOpenGLState* state = this->Window->GetState();
    state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    const float nothing[4] = { 3.0e38f, 3.0e38f, 3.0e38f, 3.0e38f };
    glClearBufferfv(GL_COLOR, 1, nothing);
    // Only where the entry pass kept an entry: the entry depth is below 1
    // there and 1 (cleared) elsewhere, and the quad is drawn at depth 1. The
    // test, made before shading (this pass writes no depth), passes over the
    // pixels without one; a discard only masks a lane, and on llvmpipe the
    // integration pass of a later pass with one entering ray took 8 % of
    // the first pass's time.
    state->vtkglDepthMask(GL_FALSE);
    state->vtkglEnable(GL_DEPTH_TEST);
    state->vtkglDepthFunc(GL_GREATER);
    glDepthRange(1.0, 1.0);
    state->vtkglEnable(GL_BLEND);
    state->vtkglBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    glDisablei(GL_BLEND, 1);
    vtkShaderProgram* program = this->IntegrationPass->Program;
    this->Window->GetShaderCache()->ReadyShaderProgram(program);
    this->SetPassUniforms(program, u);
    program->SetUniformi("firstPass", pass == 0 ? 1 : 0);
    this->EntryTriangles->Activate();
    program->SetUniformi("entryTriangles", this->EntryTriangles->GetTextureUnit());
    this->Exits[read]->Activate(); // where the rays that go on stopped
    program->SetUniformi("previousExits", this->Exits[read]->GetTextureUnit());
    if (u.Parts.Projection != 0)
    {
      // Each walking ray writes its extreme so far from the passes' before
      // (read from the other target, which the pixels that do not walk keep
      // through the copy), and the colour of it, replacing the last.
      vtkTextureObject* before = this->Projections[read];
      vtkTextureObject* after = this->Projections[1 - read];
      glCopyImageSubData(before->GetHandle(), GL_TEXTURE_2D, 0, 0, 0, 0, after->GetHandle(),
        GL_TEXTURE_2D, 0, 0, 0, 0, this->Size[0], this->Size[1], 1);
      this->Framebuffer->AddColorAttachment(2, after);
      before->Activate();
      program->SetUniformi("previousProjection", before->GetTextureUnit());
      state->vtkglDisable(GL_BLEND);
    }
    this->IntegrationPass->Render();
    glDepthRange(0.0, 1.0);
    state->vtkglDisable(GL_DEPTH_TEST);
    this->Framebuffer->RemoveDepthAttachment();
    this->Exits[read]->Deactivate();
    this->EntryTriangles->Deactivate();
    if (u.Parts.Projection != 0)
    {
      this->Projections[read]->Deactivate();
    }
    else
    {
      glEnablei(GL_BLEND, 1);
    }
    this->UnsetPassUniforms(u);
  }

  // The rays that hit the step bound marked their exit record truncated
  // (in Exits[write]): how many.
  GLuint CountTruncatedRays(int write)
  {
    vtkOpenGLState* state = this->Window->GetState();
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDisable(GL_BLEND);
    state->vtkglColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    if (!this->Truncated)
    {
      this->Truncated = new vtkOpenGLQuadHelper(this->Window, nullptr, vtkHexahedralTruncatedFS, "");
    }
    if (!this->Truncated->Program)
    {
      return 0;
    }
    this->Window->GetShaderCache()->ReadyShaderProgram(this->Truncated->Program);
    this->Exits[write]->Activate();
    this->Truncated->Program->SetUniformi("exits", this->Exits[write]->GetTextureUnit());
    this->CountSamples(true);
    this->Truncated->Render();
    const GLuint truncated = this->CountSamples(false);
    this->Exits[write]->Deactivate();
    return truncated;
  }

  // The smallest box (x, y, width, height) that holds the pixels whose rays
  // can enter again or go on after the pass that wrote Exits[read]: those
  // that left the mesh, stopped for the loop budget or at the step bound
  // (their exit's first channel is below 3e38, the mark of a ray that is
  // done); false if there are none.
  // On a software rasterizer the later entry passes draw only there: on
  // llvmpipe an entry pass costs about the same wherever its fragments are
  // discarded (10 ms at 256 x 256 on the combustor), and after the second
  // pass a few rays are left. A GPU discards them at the shader's first
  // lines, for less than the read back would cost (not measured).
  bool FindReenteringBox(int read, int box[4])
  {
    const int width = this->Size[0], height = this->Size[1];
    this->ExitTs.resize(static_cast<size_t>(width) * height);
    this->Exits[read]->Activate();
    this->Window->GetState()->vtkglPixelStorei(GL_PACK_ALIGNMENT, 4);
    glGetTexImage(GL_TEXTURE_2D, 0, GL_RED, GL_FLOAT, this->ExitTs.data());
    this->Exits[read]->Deactivate();
    int low[2] = { width, height }, high[2] = { -1, -1 };
    for (int y = 0; y < height; ++y)
    {
      const float* row = this->ExitTs.data() + static_cast<size_t>(y) * width;
      for (int x = 0; x < width; ++x)
      {
        if (row[x] < 1.0e38f)
        {
          low[0] = std::min(low[0], x);
          high[0] = std::max(high[0], x);
          low[1] = std::min(low[1], y);
          high[1] = y;
        }
      }
    }
    box[0] = low[0];
    box[1] = low[1];
    box[2] = high[0] - low[0] + 1;
    box[3] = high[1] - low[1] + 1;
    return high[1] >= 0;
  }

  // The depth-peeling passes: each entry pass keeps the nearest boundary
  // entry behind each ray's previous exit, its integration pass walks from
  // there; until no ray enters again or MaximumNumberOfPasses. Returns
  // which of the two projection targets holds the last pass's extremes.
  int RunPasses(vtkHexahedralRayCastMapper* self, const PassUniforms& u)
  {
    int read = 0; // Exits[read] holds the previous pass's exits
    const bool software = vtkHexahedralRayCastMapper::IsSoftwareRenderer(this->Window);
    for (int pass = 0; pass < self->MaximumNumberOfPasses; ++pass)
    {
      const int write = 1 - read;
      int box[4] = { 0, 0, this->Size[0], this->Size[1] };
      if (pass > 0 && software && !this->FindReenteringBox(read, box))
      {
        break;
      }
      this->Framebuffer->AddColorAttachment(1, this->Exits[write]);
      this->Framebuffer->AddDepthAttachment(this->EntryDepth);
      if (this->RunEntryPass(u, pass, read, box) == 0)
      {
        break;
      }
      ++self->LastNumberOfPasses;
      this->RunIntegrationPass(u, pass, read);
      self->LastNumberOfTruncatedRays += this->CountTruncatedRays(write);
      read = write;
    }
    return read;
  }

  // CaptureFloatImage: the accumulated RGBA into the float image, and the
  // first surface crossings or the projection's extremes (`projection`).
  void DownloadCaptures(
    const BlendParts& parts, bool captureSurfaces, int width, int height, int projection)
  {
    vtkPixelBufferObject* pixels = this->Accumulation->Download();
    vtkNew<vtkFloatArray> rgba;
    rgba->SetName("RGBA");
    rgba->SetNumberOfComponents(4);
    rgba->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
    const float* mapped = static_cast<const float*>(pixels->MapPackedBuffer());
    std::copy(mapped, mapped + 4 * static_cast<size_t>(width) * height, rgba->GetPointer(0));
    pixels->UnmapPackedBuffer();
    pixels->Delete();
    this->FloatImage->SetDimensions(width, height, 1);
    this->FloatImage->GetPointData()->Initialize();
    this->FloatImage->GetPointData()->SetScalars(rgba);
    if (captureSurfaces)
    {
      this->DownloadSurfaceCapture(width, height);
    }
    if (parts.Projection != 0)
    {
      this->DownloadProjectionCapture(width, height, this->Projections[projection]);
    }
  }

  // Warnings for a frame that reached a limit: the step bound (or the
  // software rasterizer's loop budget), or the passes.
  void ReportFrameLimits(vtkHexahedralRayCastMapper* self)
  {
    if (self->LastNumberOfTruncatedRays > 0)
    {
      vtkWarningWithObjectMacro(self, << self->LastNumberOfTruncatedRays
                      << " rays stopped at MaximumStepsPerRay (" << self->MaximumStepsPerRay << ")"
                      << (vtkHexahedralRayCastMapper::IsSoftwareRenderer(this->Window) ? " or at this OpenGL's loop budget" : "")
                      << " in this frame.");
    }
    if (self->LastNumberOfPasses == self->MaximumNumberOfPasses)
    {
      vtkWarningWithObjectMacro(self, << "The frame used all " << self->MaximumNumberOfPasses
                                      << " depth-peeling passes; rays may miss later entries.");
    }
  }

  void Release(vtkWindow* window)
  {
    for (TextureBuffer* b : { &this->NodeScalars, &this->NodeOptics, &this->IsoValues, &this->IsoOptics })
    {
      b->Release(window);
    }
    this->MeshBuffers->ReleaseGraphicsResources(window);
    this->InvisiblePackCount = -1;
    this->ClassifiedCount = 0;
    this->EntryPass.ReleaseGraphicsResources(window);
    delete this->IntegrationPass;
    this->IntegrationPass = nullptr;
    delete this->Composite;
    this->Composite = nullptr;
    delete this->Truncated;
    this->Truncated = nullptr;
    for (vtkTextureObject* texture : { this->Accumulation.Get(), this->Exits[0].Get(),
           this->Exits[1].Get(), this->EntryDepth.Get(), this->EntryTriangles.Get(),
           this->SceneDepth.Get(),
           this->SurfaceNormals.Get(), this->SurfaceDepths.Get(), this->Projections[0].Get(),
           this->Projections[1].Get() })
    {
      texture->ReleaseGraphicsResources(window);
    }
    this->Framebuffer->ReleaseGraphicsResources(window);
    this->SceneFramebuffer->ReleaseGraphicsResources(window);
    if (this->Query)
    {
      glDeleteQueries(1, &this->Query);
      this->Query = 0;
    }
    this->ShaderKey.clear();
    this->UploadedPackCount = -1;
    this->UploadedProperty = nullptr;
    this->Size[0] = this->Size[1] = 0;
    this->SceneDepthFormat = -1;
    this->Window = nullptr;
  }
};

//------------------------------------------------------------------------------
vtkHexahedralRayCastMapper::vtkHexahedralRayCastMapper()
  : Internals(new vtkInternals)
{
  this->Internals->Mesh = this->Mesh;
  this->Internals->FloatImage = this->FloatImage;
}

//------------------------------------------------------------------------------
vtkHexahedralRayCastMapper::~vtkHexahedralRayCastMapper()
{
  if (this->CPUMapper)
  {
    this->CPUMapper->Delete();
  }
}

//------------------------------------------------------------------------------
vtkImageData* vtkHexahedralRayCastMapper::GetFloatImage()
{
  if (this->LastUsedRenderMode == CPURenderMode && this->CPUMapper)
  {
    return this->CPUMapper->GetFloatImage();
  }
  return this->FloatImage;
}

//------------------------------------------------------------------------------
bool vtkHexahedralRayCastMapper::IsSoftwareRenderer(vtkRenderWindow* window)
{
  vtkOpenGLRenderWindow* gl = vtkOpenGLRenderWindow::SafeDownCast(window);
  if (!gl || !gl->GetState())
  {
    return false;
  }
  std::string name = gl->GetState()->GetRenderer();
  std::transform(name.begin(), name.end(), name.begin(),
    [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* software : SoftwareRenderers)
  {
    if (name.find(software) != std::string::npos)
    {
      return true;
    }
  }
  return false;
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralRayCastMapper::GetLargestTextureBuffer(vtkHexahedralMesh* mesh, bool fp64)
{
  return vtkHexahedralMeshBuffers::GetLargestTextureBuffer(mesh, fp64);
}

//------------------------------------------------------------------------------
// Which path draws this frame: the one requested, or for DefaultRenderMode
// the CPU where OpenGL is software or lacks what the GPU path needs.
int vtkHexahedralRayCastMapper::ComputeRenderMode(vtkRenderer* renderer)
{
  if (this->RequestedRenderMode != DefaultRenderMode)
  {
    return this->RequestedRenderMode;
  }
  vtkOpenGLRenderWindow* window = vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow());
  if (!window || IsSoftwareRenderer(window))
  {
    return CPURenderMode;
  }
  window->MakeCurrent();
  if (this->UseDoublePrecision && !GLEW_ARB_gpu_shader_fp64)
  {
    return CPURenderMode;
  }
  if (this->GetProjection() != 0 && !HasProjectionSupport())
  {
    return CPURenderMode;
  }
  GLint contextTexels = 0;
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &contextTexels);
  const bool capped =
    this->MaximumTextureBufferSize > 0 && this->MaximumTextureBufferSize < contextTexels;
  const vtkIdType maximumTexels = capped ? this->MaximumTextureBufferSize : contextTexels;
  if (GetLargestTextureBuffer(this->UpdateMesh(), this->UseDoublePrecision) > maximumTexels)
  {
    return CPURenderMode;
  }
  return GPURenderMode;
}

//------------------------------------------------------------------------------
void vtkHexahedralRayCastMapper::Render(vtkRenderer* renderer, vtkVolume* volume)
{
  if (!renderer || !volume || !volume->GetProperty())
  {
    return;
  }
  this->LastUsedRenderMode = this->ComputeRenderMode(renderer);
  if (this->LastUsedRenderMode == CPURenderMode)
  {
    this->RenderOnCPU(renderer, volume);
  }
  else
  {
    this->RenderOnGPU(renderer, volume);
  }
}

//------------------------------------------------------------------------------
// The C++ ray caster with this mapper's options, input and packed mesh.
void vtkHexahedralRayCastMapper::RenderOnCPU(vtkRenderer* renderer, vtkVolume* volume)
{
  if (!this->CPUMapper)
  {
    // Its errors, warnings and progress are this mapper's, as
    // vtkSmartVolumeMapper forwards its internal mappers' events; errors and
    // warnings are raised again (RaiseAsOwn), so that they are printed where
    // nothing observes this mapper.
    this->CPUMapper = vtkHexahedralReferenceMapper::New();
    vtkNew<vtkEventForwarderCommand> forward;
    forward->SetTarget(this);
    this->CPUMapper->AddObserver(vtkCommand::ProgressEvent, forward);
    vtkNew<vtkCallbackCommand> raise;
    raise->SetCallback(RaiseAsOwn);
    raise->SetClientData(this);
    for (unsigned long event : { vtkCommand::ErrorEvent, vtkCommand::WarningEvent })
    {
      this->CPUMapper->AddObserver(event, raise);
    }
  }
  vtkHexahedralReferenceMapper* cpu = this->CPUMapper;
  cpu->ShallowCopy(this);
  if (this->GetNumberOfInputConnections(0) > 0)
  {
    cpu->SetInputConnection(this->GetInputConnection(0, 0));
  }
  else
  {
    cpu->SetInputDataObject(this->GetInputDataObject(0, 0));
  }
  cpu->Render(renderer, volume);
  this->LastNumberOfPasses = 1;
  this->LastNumberOfTruncatedRays = cpu->GetNumberOfTruncatedRays();
  this->LastImageSampleDistance = cpu->GetLastImageSampleDistance();
  this->LastNumberOfRays = cpu->GetLastNumberOfRays();
  this->LastNumberOfCellSteps = cpu->GetLastNumberOfCellSteps();
  this->LastNumberOfSkippedCells = cpu->GetLastNumberOfSkippedCells();
  this->LastRenderTime = cpu->GetLastRenderTime();
  this->LastBytesPerCell = cpu->GetLastBytesPerCell();
}

//------------------------------------------------------------------------------
void vtkHexahedralRayCastMapper::RenderOnGPU(vtkRenderer* renderer, vtkVolume* volume)
{
  vtkInternals& in = *this->Internals;
  vtkOpenGLRenderWindow* window = vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow());
  if (!window || !volume || !volume->GetProperty())
  {
    return;
  }
  in.UseWindow(window);
  this->LastNumberOfPasses = 0;
  this->LastNumberOfTruncatedRays = 0;
  in.Mesh = this->UpdateMesh();
  const bool fp64 = this->UseDoublePrecision;
  if (!in.FitsTextureBuffers(this, fp64))
  {
    return;
  }
  vtkVolumeProperty* property = volume->GetProperty();
  in.UploadScene(this, property, fp64);
  vtkOpenGLCheckErrorMacro("failed after uploading the mesh and the transfer function");
  BlendParts parts;
  if (!in.ReadyParts(this, property, parts))
  {
    in.FloatImage->Initialize(); // nothing drawn, nothing captured (not the last frame's)
    return;
  }
  const bool captureSurfaces = this->CaptureFloatImage && parts.Surfaces;
  if (!in.ReadyPrograms(this, parts, captureSurfaces))
  {
    return;
  }

  int width, height, x0, y0;
  renderer->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width <= 0 || height <= 0)
  {
    return;
  }
  // Level of detail: one ray every `distance` pixels, stretched over the tile.
  const float distance = this->BeginFrame(renderer, volume);
  const int rayWidth = std::max(1, static_cast<int>(width / distance));
  const int rayHeight = std::max(1, static_cast<int>(height / distance));
  in.ReadyTargets(rayWidth, rayHeight);
  in.CaptureSceneDepth(renderer, rayWidth, rayHeight);
  vtkOpenGLCheckErrorMacro("failed after readying the targets and the scene's depth");

  RayFrame rays;
  MakeRayFrame(renderer, volume, in.Mesh->GetShift(), rays);
  SurfaceUniforms surfaces;
  if (parts.Surfaces)
  {
    in.MakeSurfaceUniforms(this, renderer, volume, surfaces);
  }
  PassUniforms uniforms{ &rays, &surfaces, parts, fp64,
    { static_cast<float>(rayWidth), static_cast<float>(rayHeight) },
    this->EarlyTerminationOpacity >= 1.0 ? 2.0f : static_cast<float>(this->EarlyTerminationOpacity),
    this->MaximumStepsPerRay, static_cast<float>(this->GetFieldToleranceInScalarUnits(false)),
    static_cast<float>(vtkHexahedralIsoparametric::SettledStep(this->GetFieldToleranceFraction(false))),
    static_cast<float>(std::max(property->GetScalarOpacityUnitDistance(0), 1e-300)) };

  SavedState saved(window->GetState()); // until the frame is drawn over the scene
  in.BindTargets(parts, captureSurfaces, rayWidth, rayHeight);
  const int projection = in.RunPasses(this, uniforms);
  in.Framebuffer->RestorePreviousBindingsAndBuffers();
  vtkOpenGLCheckErrorMacro("failed after the depth-peeling passes");
  if (this->CaptureFloatImage)
  {
    in.DownloadCaptures(parts, captureSurfaces, rayWidth, rayHeight, projection);
  }

  // Over the scene, premultiplied, inside the renderer's viewport; no depth written.
  vtkHexahedralImageComposite::Draw(window, renderer, in.Accumulation, in.Composite);
  vtkOpenGLCheckErrorMacro("failed after drawing the image over the scene");
  if (this->AutoAdjustSampleDistances)
  {
    glFinish(); // the frame's time, not its submission's, drives the next distance
  }
  this->LastBytesPerCell = vtkHexahedralMeshBuffers::GetBytesPerCell(this->Mesh, fp64) +
    (parts.SmoothNormals ? vtkHexahedralMeshBuffers::GetGradientBytesPerCell(this->Mesh) : 0.0) +
    (parts.Isoparametric ? vtkHexahedralMeshBuffers::GetIsoparametricBytesPerCell(this->Mesh) : 0.0);
  this->EndFrame(static_cast<vtkIdType>(rayWidth) * rayHeight, 0, 0);
  in.ReportFrameLimits(this);
}

//------------------------------------------------------------------------------
void vtkHexahedralRayCastMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Internals->Release(window);
  if (this->CPUMapper)
  {
    this->CPUMapper->ReleaseGraphicsResources(window);
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralRayCastMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "RequestedRenderMode: " << this->RequestedRenderMode << "\n";
  os << indent << "LastUsedRenderMode: " << this->LastUsedRenderMode << "\n";
  os << indent << "MaximumNumberOfPasses: " << this->MaximumNumberOfPasses << "\n";
  os << indent << "MaximumTextureBufferSize: " << this->MaximumTextureBufferSize << "\n";
  os << indent << "LastNumberOfPasses: " << this->LastNumberOfPasses << "\n";
  os << indent << "LastNumberOfTruncatedRays: " << this->LastNumberOfTruncatedRays << "\n";
  os << indent << "NumberOfCellUploads: " << this->NumberOfCellUploads << "\n";
  os << indent << "NumberOfTransferFunctionUploads: " << this->NumberOfTransferFunctionUploads
     << "\n";
  os << indent << "NumberOfShaderBuilds: " << this->NumberOfShaderBuilds << "\n";
}
