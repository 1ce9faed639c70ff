// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralRayCastMapper.h"

#include "vtkCamera.h"
#include "vtkDoubleArray.h"
#include "vtkEventForwarderCommand.h"
#include "vtkFloatArray.h"
#include "vtkHexahedralReferenceMapper.h"
#include "vtkHexahedralImageComposite.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralMeshBuffers.h"
#include "vtkHexahedralRayIntegration.h"
#include "vtkHexahedralTextureBuffer.h"
#include "vtkHexahedralThreads.h"
#include "vtkHexahedralWalk.h"
#include "vtkImageData.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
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
  vtkHexahedralRayIntegration::TransferFunctionTable Table;
  std::vector<double> IsoTable; // the iso values, sorted
  vtkVolumeProperty* UploadedProperty = nullptr;
  vtkMTimeType UploadedPropertyTime = 0;

  vtkOpenGLHelper EntryPass, IntegrationPass;
  std::string ShaderKey;
  vtkOpenGLQuadHelper* Composite = nullptr;
  vtkOpenGLQuadHelper* Truncated = nullptr;

  // Render targets: accumulated RGBA, the exits of the last two passes,
  // the entry depth of a pass, and a copy of the scene's depth.
  vtkNew<vtkOpenGLFramebufferObject> Framebuffer;
  vtkNew<vtkOpenGLFramebufferObject> SceneFramebuffer;
  vtkNew<vtkTextureObject> Accumulation;
  vtkNew<vtkTextureObject> Exits[2];
  vtkNew<vtkTextureObject> EntryDepth;
  vtkNew<vtkTextureObject> SceneDepth;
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

  // The two programs for the current options; rebuilt only when they change.
  bool ReadyPrograms(vtkHexahedralRayCastMapper* self, const BlendParts& parts,
    bool capture)
  {
    const int maximumGaussPoints = 8; // the shader's rules
    const int n = std::min(self->GetNumberOfGaussPoints(), maximumGaussPoints);
    const bool fp64 = self->GetUseDoublePrecision();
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
      // eighth of that.
      variant += "#define HRC_LOOP_BUDGET 8000\n";
    }
    const std::string key = std::to_string(n) + (fp64 ? "d" : "f") + variant;
    if (key == this->ShaderKey && this->EntryPass.Program && this->IntegrationPass.Program)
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
      // The extension must directly follow the #version line.
      bool ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Extensions",
        std::string(fp64 || exactSides ? "#extension GL_ARB_gpu_shader_fp64 : enable\n" : "") +
          "#extension GL_ARB_gpu_shader5 : enable");
      ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Dec",
             declarations + (entry ? "#define HRC_ENTRY_PASS\n" : "")) &&
        ok;
      ok = vtkShaderProgram::Substitute(
             fs, "//VTK::HexRayCast::Kernels", vtkHexahedralRayIntegrationGLSL) &&
        ok;
      ok = vtkShaderProgram::Substitute(fs, "//VTK::HexRayCast::Walk",
             vtkHexahedralMeshBuffers::GetShaderDeclarations() + vtkHexahedralWalk::TablesGLSL() +
               vtkHexahedralWalkGLSL) &&
        ok;
      ok = vtkShaderProgram::Substitute(
             fs, "//VTK::HexRayCast::Isoparametric", vtkHexahedralIsoparametricGLSL) &&
        ok;
      if (!ok)
      {
        vtkErrorWithObjectMacro(self, << "The ray-cast shader lacks one of its tags.");
        return false;
      }
      vtkOpenGLHelper& pass = entry ? this->EntryPass : this->IntegrationPass;
      pass.Program = this->Window->GetShaderCache()->ReadyShaderProgram(
        vtkHexahedralBoundaryVS, fs.c_str(), "");
      if (!pass.Program)
      {
        vtkErrorWithObjectMacro(self, << "The ray-cast shader did not compile.");
        return false;
      }
      pass.VAO->ShaderProgramChanged();
      pass.ShaderSourceTime.Modified();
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
    this->IntegrationPass.ReleaseGraphicsResources(window);
    delete this->Composite;
    this->Composite = nullptr;
    delete this->Truncated;
    this->Truncated = nullptr;
    for (vtkTextureObject* texture : { this->Accumulation.Get(), this->Exits[0].Get(),
           this->Exits[1].Get(), this->EntryDepth.Get(), this->SceneDepth.Get(),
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
// Whether the current context can carry an intensity projection from pass
// to pass (HRC_PROJECTION's copy and clear of its targets).
namespace
{
bool HasProjectionSupport()
{
  return (GLEW_VERSION_4_3 || GLEW_ARB_copy_image) && (GLEW_VERSION_4_4 || GLEW_ARB_clear_texture);
}
} // namespace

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
    // vtkSmartVolumeMapper forwards its internal mappers' events.
    this->CPUMapper = vtkHexahedralReferenceMapper::New();
    vtkNew<vtkEventForwarderCommand> forward;
    forward->SetTarget(this);
    for (unsigned long event :
      { vtkCommand::ErrorEvent, vtkCommand::WarningEvent, vtkCommand::ProgressEvent })
    {
      this->CPUMapper->AddObserver(event, forward);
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
  if (in.Window && in.Window != window)
  {
    in.Release(in.Window);
  }
  in.Window = window;
  this->LastNumberOfPasses = 0;
  this->LastNumberOfTruncatedRays = 0;

  in.Mesh = this->UpdateMesh();
  const bool fp64 = this->UseDoublePrecision;
  GLint contextTexels = 0;
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &contextTexels);
  const bool capped =
    this->MaximumTextureBufferSize > 0 && this->MaximumTextureBufferSize < contextTexels;
  const vtkIdType maximumTexels = capped ? this->MaximumTextureBufferSize : contextTexels;
  const vtkIdType needed = GetLargestTextureBuffer(in.Mesh, fp64);
  if (needed > maximumTexels)
  {
    vtkErrorMacro(<< "The mesh (" << in.Mesh->GetNumberOfCells() << " cells) needs " << needed
                  << " texels in one texture buffer, more than "
                  << (capped ? "MaximumTextureBufferSize" : "this OpenGL's GL_MAX_TEXTURE_BUFFER_SIZE")
                  << " of " << maximumTexels << "; it is not rendered."
                  << (fp64 ? " Single precision needs half as many." : ""));
    in.FloatImage->Initialize();
    return;
  }
  if (in.UploadedPackCount != in.Mesh->GetPackCount() || in.UploadedDouble != fp64)
  {
    in.UploadMesh(this, fp64);
    in.UploadedPackCount = in.Mesh->GetPackCount();
  }
  vtkVolumeProperty* property = volume->GetProperty();
  if (in.UploadedProperty != property || in.UploadedPropertyTime != property->GetMTime() ||
    in.UploadedDouble != fp64)
  {
    in.UploadTransferFunction(this, property, fp64);
  }
  in.UploadedDouble = fp64;
  vtkOpenGLCheckErrorMacro("failed after uploading the mesh and the transfer function");
  BlendParts parts;
  this->GetBlendParts(parts.Volume, parts.Surfaces);
  parts.Surfaces = parts.Surfaces && in.IsoCount > 0;
  parts.Projection = this->GetProjection();
  // The isoparametric field where some cell's differs from the fitted one
  // (a constant field per cell has no interpolation).
  parts.Isoparametric = this->FieldModel == ISOPARAMETRIC_FIELD && !in.Mesh->GetCellData() &&
    in.Mesh->GetNumberOfIsoparametricCells() > 0;
  if (parts.Isoparametric && in.MeshBuffers->GetUploadedIsoparametricBytes() == 0 &&
    !in.MeshBuffers->UploadIsoparametricCells(in.Mesh))
  {
    vtkErrorMacro(<< "The cells of the isoparametric field model could not be uploaded.");
    return;
  }
  if (parts.Projection != 0 && !HasProjectionSupport())
  {
    vtkErrorMacro(<< "Maximum and minimum intensity projection on the GPU path need OpenGL 4.3 "
                     "and 4.4 (or GL_ARB_copy_image and GL_ARB_clear_texture); use the CPU path.");
    return;
  }
  parts.SmoothNormals = parts.Surfaces && property->GetShade(0) &&
    this->SurfaceNormalMode == SMOOTH_NORMALS && !in.Mesh->GetCellData();
  if (parts.SmoothNormals && in.MeshBuffers->GetUploadedGradientBytes() == 0 &&
    !in.MeshBuffers->UploadPointGradients(in.Mesh))
  {
    vtkErrorMacro(<< "The point gradients of smooth normals could not be uploaded.");
    return;
  }
  const bool captureSurfaces = this->CaptureFloatImage && parts.Surfaces;
  in.InvisibleCount = 0;
  if (this->SkipInvisibleCells && parts.Projection == 0) // a projection reaches every cell
  {
    in.UploadInvisibleCells(this, parts);
    in.InvisibleCount = in.ClassifiedCount;
  }
  this->LastNumberOfInvisibleCells = in.InvisibleCount;
  const bool drawn = parts.Volume || parts.Surfaces || parts.Projection != 0;
  const bool tabled = parts.Volume || parts.Projection != 0; // needs the transfer function's nodes
  if (in.MeshBuffers->GetNumberOfBoundaryTriangles() == 0 || !drawn ||
    (tabled && in.NodeCount == 0) || !in.ReadyPrograms(this, parts, captureSurfaces))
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

  // Shifted data -> world -> clip, in double, then inverted for the rays.
  const double* shift = in.Mesh->GetShift();
  vtkNew<vtkMatrix4x4> shiftToWorld;
  shiftToWorld->DeepCopy(volume->GetMatrix());
  vtkNew<vtkMatrix4x4> translate;
  for (int i = 0; i < 3; ++i)
  {
    translate->SetElement(i, 3, shift[i]);
  }
  vtkMatrix4x4::Multiply4x4(shiftToWorld, translate, shiftToWorld);
  vtkNew<vtkMatrix4x4> shiftToClip;
  vtkMatrix4x4::Multiply4x4(renderer->GetActiveCamera()->GetCompositeProjectionTransformMatrix(
                              renderer->GetTiledAspectRatio(), -1.0, 1.0),
    shiftToWorld, shiftToClip);
  vtkNew<vtkMatrix4x4> clipToShift;
  vtkMatrix4x4::Invert(shiftToClip, clipToShift);
  // The pixel rays' near points and spans to the far plane, affine in the
  // pixel's NDC (x, y) (a camera's projection divides by a w that depends on
  // the depth alone): their value at (0, 0) and steps per unit of x and y,
  // in double. The shader would cancel catastrophically unprojecting the far
  // plane in float when near / far is small.
  double nearPoint[3][3], farSpan[3][3];
  {
    const auto unproject = [&](double x, double y, double z, double p[3]) {
      double h[4] = { x, y, z, 1.0 };
      clipToShift->MultiplyPoint(h, h);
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
      nearPoint[0][i] = n[0][i];
      farSpan[0][i] = f[0][i] - n[0][i];
      for (int k = 1; k < 3; ++k)
      {
        nearPoint[k][i] = n[k][i] - n[0][i];
        farSpan[k][i] = (f[k][i] - n[k][i]) - farSpan[0][i];
      }
    }
  }

  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglViewport savedViewport(state);
  vtkOpenGLState::ScopedglBlendFuncSeparate savedBlend(state);
  vtkOpenGLState::ScopedglDepthMask savedDepthMask(state);
  vtkOpenGLState::ScopedglDepthFunc savedDepthFunc(state);
  vtkOpenGLState::ScopedglColorMask savedColorMask(state);
  vtkOpenGLState::ScopedglClearColor savedClearColor(state);
  vtkOpenGLState::ScopedglEnableDisable savedBlending(state, GL_BLEND);
  vtkOpenGLState::ScopedglEnableDisable savedDepthTest(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable savedCulling(state, GL_CULL_FACE);

  // The renderer's scissor box is in window coordinates; the passes draw
  // into their own targets from (0, 0).
  vtkOpenGLState::ScopedglEnableDisable savedScissor(state, GL_SCISSOR_TEST);
  vtkOpenGLState::ScopedglScissor savedScissorBox(state);
  state->vtkglDisable(GL_SCISSOR_TEST);
  in.Framebuffer->SaveCurrentBindingsAndBuffers();
  in.Framebuffer->Bind();
  in.Framebuffer->AddColorAttachment(1, in.Exits[1]);
  if (captureSurfaces)
  {
    in.ReadySurfaceTargets();
    in.Framebuffer->AddColorAttachment(2, in.SurfaceNormals);
    in.Framebuffer->AddColorAttachment(3, in.SurfaceDepths);
    in.Framebuffer->ActivateDrawBuffers(4);
    const float none[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
    glClearBufferfv(GL_COLOR, 2, none);
    glClearBufferfv(GL_COLOR, 3, none);
  }
  else if (parts.Projection != 0)
  {
    in.ReadyProjectionTargets();
    in.Framebuffer->AddColorAttachment(2, in.Projections[1]);
    in.Framebuffer->ActivateDrawBuffers(3);
  }
  else
  {
    in.Framebuffer->ActivateDrawBuffers(2);
  }
  state->vtkglViewport(0, 0, rayWidth, rayHeight);
  state->vtkglDisable(GL_CULL_FACE);
  state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  state->vtkglClearColor(0.0, 0.0, 0.0, 0.0);
  state->vtkglClear(GL_COLOR_BUFFER_BIT);

  const float viewportSize[2] = { static_cast<float>(rayWidth), static_cast<float>(rayHeight) };
  const float stop =
    this->EarlyTerminationOpacity >= 1.0 ? 2.0f : static_cast<float>(this->EarlyTerminationOpacity);
  // Iso-surfaces: normals to world space, the material and the lights.
  vtkNew<vtkMatrix4x4> normalToWorld;
  vtkMatrix4x4::Invert(volume->GetMatrix(), normalToWorld);
  float normalMatrix[9]; // column-major inverse transpose of the matrix's 3x3
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      normalMatrix[3 * i + j] = static_cast<float>(normalToWorld->GetElement(i, j));
    }
  }
  double viewDirection[3];
  renderer->GetActiveCamera()->GetDirectionOfProjection(viewDirection);
  const vtkHexahedralRayIntegration::SurfaceLighting lighting =
    vtkHexahedralRayIntegration::MakeSurfaceLighting(
      property, vtkHexahedralRayIntegration::CollectLights(renderer, viewDirection));
  const int maximumLights = vtkHexahedralRayIntegration::MaximumShaderLights;
  const int lightCount = std::min(static_cast<int>(lighting.Lights.size()), maximumLights);
  if (parts.Surfaces && lighting.Shade && static_cast<int>(lighting.Lights.size()) > maximumLights)
  {
    vtkWarningMacro(<< "Iso-surfaces are lit by the first " << maximumLights << " of "
                    << lighting.Lights.size() << " lights.");
  }
  float lightPosition[8][4] = {}, lightDirection[8][3] = {}, lightDiffuse[8][3] = {},
        lightSpecular[8][3] = {}, lightAttenuation[8][3] = {}, lightCone[8][2] = {};
  for (int i = 0; i < lightCount; ++i)
  {
    const vtkHexahedralRayIntegration::SurfaceLight& l = lighting.Lights[i];
    for (int c = 0; c < 3; ++c)
    {
      lightPosition[i][c] = static_cast<float>(l.Position[c]);
      lightDirection[i][c] = static_cast<float>(l.Direction[c]);
      lightDiffuse[i][c] = static_cast<float>(l.Diffuse[c]);
      lightSpecular[i][c] = static_cast<float>(l.Specular[c]);
      lightAttenuation[i][c] = static_cast<float>(l.Attenuation[c]);
    }
    lightPosition[i][3] = l.Positional ? 1.0f : 0.0f;
    lightCone[i][0] = static_cast<float>(l.ConeCosine);
    lightCone[i][1] = static_cast<float>(l.Exponent);
  }
  const float material[4] = { static_cast<float>(lighting.Ambient),
    static_cast<float>(lighting.Diffuse), static_cast<float>(lighting.Specular),
    static_cast<float>(lighting.SpecularPower) };
  auto setSurfaceUniforms = [&](vtkShaderProgram* program) {
    program->SetUniformi("isoCount", in.IsoCount);
    program->SetUniformMatrix3x3("normalMatrix", normalMatrix);
    program->SetUniformi("shade", lighting.Shade ? 1 : 0);
    program->SetUniform4f("material", material);
    program->SetUniformi("lightCount", lightCount);
    program->SetUniform4fv("lightPosition", maximumLights, lightPosition);
    program->SetUniform3fv("lightDirection", maximumLights, lightDirection);
    program->SetUniform3fv("lightDiffuse", maximumLights, lightDiffuse);
    program->SetUniform3fv("lightSpecular", maximumLights, lightSpecular);
    program->SetUniform3fv("lightAttenuation", maximumLights, lightAttenuation);
    program->SetUniform2fv("lightCone", maximumLights, lightCone);
    for (const auto& b : { std::make_pair("isoValues", &in.IsoValues),
           std::make_pair("isoOptics", &in.IsoOptics) })
    {
      b.second->Texture->Activate();
      program->SetUniformi(b.first, b.second->Texture->GetTextureUnit());
    }
  };

  auto setUniforms = [&](vtkShaderProgram* program) {
    SetMatrixUniform(program, "MCDCMatrix", shiftToClip);
    SetRealMatrixUniform(program, "DCMCMatrix", clipToShift, fp64);
    for (int k = 0; k < 3; ++k)
    {
      const std::string index = "[" + std::to_string(k) + "]";
      SetRealVectorUniform(program, ("nearPoint" + index).c_str(), nearPoint[k], fp64);
      SetRealVectorUniform(program, ("farSpan" + index).c_str(), farSpan[k], fp64);
    }
    SetRealMatrixUniform(program, "MCWCMatrix", shiftToWorld, fp64);
    program->SetUniform2f("viewportSize", viewportSize);
    program->SetUniformf("stopOpacity", stop);
    program->SetUniformi("maximumSteps", this->MaximumStepsPerRay);
    program->SetUniformi("nodeCount", in.NodeCount);
    if (parts.Isoparametric)
    {
      program->SetUniformf("fieldTolerance",
        static_cast<float>(this->GetFieldToleranceInScalarUnits(false)));
    }
    if (parts.Projection != 0)
    {
      program->SetUniformf("unitDistance",
        static_cast<float>(std::max(property->GetScalarOpacityUnitDistance(0), 1e-300)));
    }
    in.MeshBuffers->Bind(program);
    if (in.Mesh->GetCoefficientFrame() == vtkHexahedralMesh::GLOBAL_FRAME)
    {
      const double* shift = in.Mesh->GetShift();
      const double origin[3] = { -shift[0], -shift[1], -shift[2] };
      SetRealVectorUniform(program, "globalOrigin", origin, fp64);
    }
    const std::pair<const char*, TextureBuffer*> buffers[] = { { "nodeScalars", &in.NodeScalars },
      { "nodeOptics", &in.NodeOptics } };
    for (const auto& b : buffers)
    {
      b.second->Texture->Activate();
      program->SetUniformi(b.first, b.second->Texture->GetTextureUnit());
    }
    in.SceneDepth->Activate();
    program->SetUniformi("sceneDepth", in.SceneDepth->GetTextureUnit());
    if (parts.Surfaces)
    {
      setSurfaceUniforms(program);
    }
  };
  auto deactivate = [&]() {
    in.MeshBuffers->Unbind();
    for (TextureBuffer* b : { &in.NodeScalars, &in.NodeOptics })
    {
      b->Texture->Deactivate();
    }
    in.SceneDepth->Deactivate();
    if (parts.Surfaces)
    {
      in.IsoValues.Texture->Deactivate();
      in.IsoOptics.Texture->Deactivate();
    }
  };

  int read = 0; // Exits[read] holds the previous pass's exits
  for (int pass = 0; pass < this->MaximumNumberOfPasses; ++pass)
  {
    const int write = 1 - read;
    in.Framebuffer->AddColorAttachment(1, in.Exits[write]);
    in.Framebuffer->AddDepthAttachment(in.EntryDepth);

    // Entry: the nearest boundary entry behind each ray's previous exit.
    state->vtkglColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    state->vtkglEnable(GL_DEPTH_TEST);
    state->vtkglDepthMask(GL_TRUE);
    state->vtkglDepthFunc(GL_LESS);
    state->vtkglClearDepth(1.0);
    state->vtkglClear(GL_DEPTH_BUFFER_BIT);
    state->vtkglDisable(GL_BLEND);
    in.MeshBuffers->BindBoundary(in.EntryPass);
    setUniforms(in.EntryPass.Program);
    in.EntryPass.Program->SetUniformi("firstPass", pass == 0 ? 1 : 0);
    in.Exits[read]->Activate();
    in.EntryPass.Program->SetUniformi("previousExits", in.Exits[read]->GetTextureUnit());
    in.CountSamples(true);
    in.MeshBuffers->DrawBoundary(in.EntryPass);
    const GLuint entering = in.CountSamples(false);
    in.Exits[read]->Deactivate();
    deactivate();
    if (entering == 0)
    {
      break;
    }
    ++this->LastNumberOfPasses;

    // Integration: walk from those entries; blend front to back into the
    // accumulation, write the exits (not blended) for the next pass. The
    // fragment shader writes its depth, so the depth test would come after
    // it: instead each fragment compares its depth with the entries' (read
    // from EntryDepth, detached) and only the one kept walks.
    state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    const float nothing[4] = { 3.0e38f, 3.0e38f, 3.0e38f, 3.0e38f };
    glClearBufferfv(GL_COLOR, 1, nothing);
    state->vtkglDepthMask(GL_FALSE);
    state->vtkglDisable(GL_DEPTH_TEST);
    in.Framebuffer->RemoveDepthAttachment();
    state->vtkglEnable(GL_BLEND);
    state->vtkglBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    glDisablei(GL_BLEND, 1);
    in.MeshBuffers->BindBoundary(in.IntegrationPass);
    setUniforms(in.IntegrationPass.Program);
    in.IntegrationPass.Program->SetUniformi("firstPass", pass == 0 ? 1 : 0);
    in.EntryDepth->Activate();
    in.IntegrationPass.Program->SetUniformi("entryDepth", in.EntryDepth->GetTextureUnit());
    if (parts.Projection != 0)
    {
      // Each walking ray writes its extreme so far from the passes' before
      // (read from the other target, which the pixels that do not walk keep
      // through the copy), and the colour of it, replacing the last.
      vtkTextureObject* before = in.Projections[read];
      vtkTextureObject* after = in.Projections[write];
      glCopyImageSubData(before->GetHandle(), GL_TEXTURE_2D, 0, 0, 0, 0, after->GetHandle(),
        GL_TEXTURE_2D, 0, 0, 0, 0, rayWidth, rayHeight, 1);
      in.Framebuffer->AddColorAttachment(2, after);
      before->Activate();
      in.IntegrationPass.Program->SetUniformi("previousProjection", before->GetTextureUnit());
      state->vtkglDisable(GL_BLEND);
    }
    in.MeshBuffers->DrawBoundary(in.IntegrationPass);
    in.EntryDepth->Deactivate();
    if (parts.Projection != 0)
    {
      in.Projections[read]->Deactivate();
    }
    else
    {
      glEnablei(GL_BLEND, 1);
    }
    deactivate();

    // Rays that hit the step bound marked their exit record truncated: count them.
    state->vtkglDisable(GL_DEPTH_TEST);
    state->vtkglDisable(GL_BLEND);
    state->vtkglColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    if (!in.Truncated)
    {
      in.Truncated = new vtkOpenGLQuadHelper(window, nullptr, vtkHexahedralTruncatedFS, "");
    }
    if (in.Truncated->Program)
    {
      window->GetShaderCache()->ReadyShaderProgram(in.Truncated->Program);
      in.Exits[write]->Activate();
      in.Truncated->Program->SetUniformi("exits", in.Exits[write]->GetTextureUnit());
      in.CountSamples(true);
      in.Truncated->Render();
      this->LastNumberOfTruncatedRays += in.CountSamples(false);
      in.Exits[write]->Deactivate();
    }
    read = write;
  }
  in.Framebuffer->RestorePreviousBindingsAndBuffers();
  vtkOpenGLCheckErrorMacro("failed after the depth-peeling passes");

  if (this->CaptureFloatImage)
  {
    vtkPixelBufferObject* pixels = in.Accumulation->Download();
    vtkNew<vtkFloatArray> rgba;
    rgba->SetName("RGBA");
    rgba->SetNumberOfComponents(4);
    rgba->SetNumberOfTuples(static_cast<vtkIdType>(rayWidth) * rayHeight);
    const float* mapped = static_cast<const float*>(pixels->MapPackedBuffer());
    std::copy(mapped, mapped + 4 * static_cast<size_t>(rayWidth) * rayHeight, rgba->GetPointer(0));
    pixels->UnmapPackedBuffer();
    pixels->Delete();
    in.FloatImage->SetDimensions(rayWidth, rayHeight, 1);
    in.FloatImage->GetPointData()->Initialize();
    in.FloatImage->GetPointData()->SetScalars(rgba);
    if (captureSurfaces)
    {
      in.DownloadSurfaceCapture(rayWidth, rayHeight);
    }
    if (parts.Projection != 0)
    {
      in.DownloadProjectionCapture(rayWidth, rayHeight, in.Projections[read]);
    }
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

  if (this->LastNumberOfTruncatedRays > 0)
  {
    vtkWarningMacro(<< this->LastNumberOfTruncatedRays << " rays stopped at MaximumStepsPerRay ("
                    << this->MaximumStepsPerRay << ")"
                    << (IsSoftwareRenderer(window) ? " or at this OpenGL's loop budget" : "")
                    << " in this frame.");
  }
  if (this->LastNumberOfPasses == this->MaximumNumberOfPasses)
  {
    vtkWarningMacro(<< "The frame used all " << this->MaximumNumberOfPasses
                    << " depth-peeling passes; rays may miss later entries.");
  }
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
