// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralMeshBuffers.h"

#include "vtkHexahedralCellFrameGLSL.h"
#include "vtkHexahedralMesh.h"
#include "vtkHexahedralMeshBuffersGLSL.h"
#include "vtkHexahedralTextureBuffer.h"
#include "vtkHexahedralThreads.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLBufferObject.h"
#include "vtkOpenGLHelper.h"
#include "vtkOpenGLIndexBufferObject.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLVertexArrayObject.h"
#include "vtkShaderProgram.h"
#include "vtk_glew.h"

#include <algorithm>
#include <unordered_map>

vtkStandardNewMacro(vtkHexahedralMeshBuffers);

namespace
{
// The layout's sizes, in bytes (see the class documentation).
constexpr double CoefficientBytes = 8 * 4; // per cell, doubled in double precision
constexpr double NeighborBytes = 6 * 4;
constexpr double PointIdBytes = 8 * 4;
constexpr double FlagBytes = 1;
constexpr double SinglePointBytes = 3 * 4, DoublePointBytes = 4 * 8;
constexpr double TriangleBytes = 4 * 4 + 3 * 4; // its texel and its 3 indices
constexpr double BoundaryPointBytes = 3 * 4;

// One byte per cell of `mesh`, byteOf(its topology bits, its index), in parallel.
template <class ByteOf>
std::vector<unsigned char> CellBytes(vtkHexahedralMesh* mesh, ByteOf&& byteOf)
{
  const vtkIdType nCells = mesh->GetNumberOfCells();
  std::vector<unsigned char> bytes(nCells);
  mesh->VisitArrays([&](const auto& arrays) {
    vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType c = begin; c < end; ++c)
      {
        bytes[c] = static_cast<unsigned char>(byteOf(arrays.Cells[c].Topology, c));
      }
    });
    return 0;
  });
  return bytes;
}
}

struct vtkHexahedralMeshBuffers::vtkInternals
{
  vtkOpenGLRenderWindow* Window = nullptr;
  vtkHexahedralTextureBuffer CoefficientsLow, CoefficientsHigh, Neighbors, Points, Flags,
    MeshPoints, Triangles;
  vtkHexahedralTextureBuffer PointGradients; // smooth normals only: not among Samplers
  vtkHexahedralTextureBuffer Isoparametric;  // the isoparametric field only: nor this
  vtkNew<vtkOpenGLBufferObject> BoundaryPoints;
  vtkNew<vtkOpenGLIndexBufferObject> BoundaryIndices;
  vtkIdType TriangleCount = 0;
  size_t BoundaryBytes = 0; // positions and indices

  std::pair<const char*, vtkHexahedralTextureBuffer*> Samplers[7] = {
    { "cellCoefficientsLow", &this->CoefficientsLow },
    { "cellCoefficientsHigh", &this->CoefficientsHigh }, { "cellNeighbors", &this->Neighbors },
    { "cellPoints", &this->Points }, { "cellFlags", &this->Flags },
    { "meshPoints", &this->MeshPoints }, { "boundaryTriangles", &this->Triangles }
  };

  // Per cell: its coefficients, neighbours and point indices.
  template <typename Real>
  bool UploadCells(const vtkHexahedralMesh::ArraysOf<Real>& arrays, vtkIdType nCells, bool fp64)
  {
    std::vector<double> low(4 * nCells), high(4 * nCells);
    std::vector<int> neighbors(6 * nCells), points(8 * nCells);
    std::vector<unsigned char> flags(nCells);
    vtkHexahedralThreads::For(0, nCells, [&](vtkIdType begin, vtkIdType end) {
      for (vtkIdType c = begin; c < end; ++c)
      {
        const auto& cell = arrays.Cells[c];
        std::copy(cell.Coefficients, cell.Coefficients + 4, low.data() + 4 * c);
        std::copy(cell.Coefficients + 4, cell.Coefficients + 8, high.data() + 4 * c);
        std::copy(cell.Neighbors, cell.Neighbors + 6, neighbors.data() + 6 * c);
        std::copy(cell.PointIds, cell.PointIds + 8, points.data() + 8 * c);
        flags[c] = static_cast<unsigned char>(cell.Topology & (InvisibleFlag - 1)); // splits, InvertedBit
      }
    });
    vtkOpenGLRenderWindow* w = this->Window;
    return this->CoefficientsLow.UploadReal(w, std::move(low), fp64) &&
      this->CoefficientsHigh.UploadReal(w, std::move(high), fp64) &&
      this->Neighbors.Upload(w, neighbors, 3, VTK_INT) &&
      this->Points.Upload(w, points, 4, VTK_INT) &&
      this->Flags.Upload(w, flags, 1, VTK_UNSIGNED_CHAR);
  }

  // Per point its position: RGB32F, or a dvec4 in double precision.
  template <typename Real>
  bool UploadPoints(const vtkHexahedralMesh::ArraysOf<Real>& arrays, vtkIdType nPoints, bool fp64)
  {
    if (!fp64)
    {
      return this->MeshPoints.Upload(this->Window,
        std::vector<float>(arrays.Points, arrays.Points + 3 * nPoints), 3, VTK_FLOAT);
    }
    std::vector<double> positions(4 * nPoints);
    for (vtkIdType p = 0; p < nPoints; ++p)
    {
      std::copy(arrays.Points + 3 * p, arrays.Points + 3 * p + 3, positions.data() + 4 * p);
    }
    return this->MeshPoints.UploadReal(this->Window, std::move(positions), true);
  }

  // The boundary: each triangle's point indices and cell for the fragments,
  // and compact float positions and indices to rasterise.
  template <typename Real>
  bool UploadBoundary(const vtkHexahedralMesh::ArraysOf<Real>& arrays, vtkIdType nTriangles)
  {
    std::unordered_map<int, unsigned int> pointIndex;
    std::vector<float> positions;
    std::vector<unsigned int> indices(3 * nTriangles);
    std::vector<int> triangles(4 * nTriangles);
    for (vtkIdType t = 0; t < nTriangles; ++t)
    {
      const auto& triangle = arrays.BoundaryTriangles[t];
      for (int k = 0; k < 3; ++k)
      {
        auto inserted = pointIndex.emplace(
          triangle.PointIds[k], static_cast<unsigned int>(positions.size() / 3));
        if (inserted.second)
        {
          for (int i = 0; i < 3; ++i)
          {
            positions.push_back(static_cast<float>(triangle.Points[k][i]));
          }
        }
        indices[3 * t + k] = inserted.first->second;
        triangles[4 * t + k] = triangle.PointIds[k];
      }
      triangles[4 * t + 3] = triangle.Cell;
    }
    this->TriangleCount = nTriangles;
    this->BoundaryBytes = positions.size() * sizeof(float) + indices.size() * sizeof(unsigned int);
    return this->Triangles.Upload(this->Window, triangles, 4, VTK_INT) &&
      (positions.empty() ||
        this->BoundaryPoints->Upload(positions, vtkOpenGLBufferObject::ArrayBuffer)) &&
      (indices.empty() ||
        this->BoundaryIndices->Upload(indices, vtkOpenGLBufferObject::ElementArrayBuffer));
  }

  void Release(vtkWindow* window)
  {
    for (auto& sampler : this->Samplers)
    {
      sampler.second->Release(window);
    }
    this->PointGradients.Release(window);
    this->Isoparametric.Release(window);
    this->BoundaryPoints->ReleaseGraphicsResources();
    this->BoundaryIndices->ReleaseGraphicsResources();
    this->TriangleCount = 0;
    this->BoundaryBytes = 0;
  }
};

//------------------------------------------------------------------------------
vtkHexahedralMeshBuffers::vtkHexahedralMeshBuffers()
  : Internals(new vtkInternals)
{
}

//------------------------------------------------------------------------------
vtkHexahedralMeshBuffers::~vtkHexahedralMeshBuffers() = default;

//------------------------------------------------------------------------------
double vtkHexahedralMeshBuffers::GetBytesPerCell(vtkHexahedralMesh* mesh, bool doublePrecision)
{
  const double cells = mesh ? static_cast<double>(mesh->GetNumberOfCells()) : 0.0;
  if (cells == 0.0)
  {
    return 0.0;
  }
  const double cellBytes =
    CoefficientBytes * (doublePrecision ? 2 : 1) + NeighborBytes + PointIdBytes + FlagBytes;
  return cellBytes + GetPointBytesPerCell(mesh, doublePrecision) + GetBoundaryBytesPerCell(mesh);
}

//------------------------------------------------------------------------------
double vtkHexahedralMeshBuffers::GetPointBytesPerCell(vtkHexahedralMesh* mesh, bool doublePrecision)
{
  const double cells = mesh ? static_cast<double>(mesh->GetNumberOfCells()) : 0.0;
  const double pointBytes = doublePrecision ? DoublePointBytes : SinglePointBytes;
  return cells == 0.0 ? 0.0 : pointBytes * mesh->GetNumberOfPoints() / cells;
}

//------------------------------------------------------------------------------
double vtkHexahedralMeshBuffers::GetBoundaryBytesPerCell(vtkHexahedralMesh* mesh)
{
  const double cells = mesh ? static_cast<double>(mesh->GetNumberOfCells()) : 0.0;
  if (cells == 0.0)
  {
    return 0.0;
  }
  return (TriangleBytes * mesh->GetNumberOfBoundaryTriangles() +
           BoundaryPointBytes * mesh->GetNumberOfBoundaryPoints()) /
    cells;
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMeshBuffers::GetLargestTextureBuffer(
  vtkHexahedralMesh* mesh, bool doublePrecision)
{
  if (!mesh)
  {
    return 0;
  }
  // 2 texels per cell (neighbours, point indices; coefficients in double),
  // 1 or 2 per point, 1 per boundary triangle.
  const vtkIdType perPoint = doublePrecision ? 2 : 1;
  return std::max({ 2 * mesh->GetNumberOfCells(), perPoint * mesh->GetNumberOfPoints(),
    mesh->GetNumberOfBoundaryTriangles() });
}

//------------------------------------------------------------------------------
bool vtkHexahedralMeshBuffers::Upload(
  vtkOpenGLRenderWindow* window, vtkHexahedralMesh* mesh, bool doublePrecision)
{
  vtkInternals& in = *this->Internals;
  in.Release(window);
  in.Window = window;
  this->UploadedBytes = 0;
  this->UploadedGradientBytes = 0;
  this->UploadedIsoparametricBytes = 0;
  const bool ok = mesh->VisitArrays([&](const auto& arrays) {
    return in.UploadCells(arrays, mesh->GetNumberOfCells(), doublePrecision) &&
      in.UploadPoints(arrays, mesh->GetNumberOfPoints(), doublePrecision) &&
      in.UploadBoundary(arrays, mesh->GetNumberOfBoundaryTriangles());
  });
  if (!ok)
  {
    in.Release(window);
    return false;
  }
  for (auto& sampler : in.Samplers)
  {
    this->UploadedBytes += sampler.second->Bytes;
  }
  this->UploadedBytes += in.BoundaryBytes;
  this->Modified();
  return true;
}

//------------------------------------------------------------------------------
bool vtkHexahedralMeshBuffers::UploadInvisibleCells(
  vtkHexahedralMesh* mesh, const std::vector<unsigned char>& invisible)
{
  vtkInternals& in = *this->Internals;
  const vtkIdType nCells = mesh->GetNumberOfCells();
  if (!in.Window || static_cast<vtkIdType>(invisible.size()) != nCells)
  {
    return false;
  }
  const std::vector<unsigned char> flags = CellBytes(mesh, [&](int topology, vtkIdType c) {
    return (topology & (InvisibleFlag - 1)) | (invisible[c] ? InvisibleFlag : 0);
  });
  return in.Flags.Upload(in.Window, flags, 1, VTK_UNSIGNED_CHAR);
}

//------------------------------------------------------------------------------
bool vtkHexahedralMeshBuffers::UploadPointGradients(vtkHexahedralMesh* mesh)
{
  vtkInternals& in = *this->Internals;
  const float* gradients = mesh->GetPointGradients();
  if (!in.Window || !gradients)
  {
    return false;
  }
  const bool ok = in.PointGradients.Upload(in.Window,
    std::vector<float>(gradients, gradients + 3 * mesh->GetNumberOfPoints()), 3, VTK_FLOAT);
  this->UploadedGradientBytes = ok ? in.PointGradients.Bytes : 0;
  return ok;
}

//------------------------------------------------------------------------------
bool vtkHexahedralMeshBuffers::UploadIsoparametricCells(vtkHexahedralMesh* mesh, double difference)
{
  vtkInternals& in = *this->Internals;
  const float* differences = mesh->GetCellModelDifferences();
  if (!in.Window || !differences)
  {
    return false;
  }
  const std::vector<unsigned char> flags = CellBytes(mesh, [&](int topology, vtkIdType c) {
    return ((topology >> vtkHexahedralMesh::IsoparametricBit) & 1) && differences[c] > difference;
  });
  const bool ok = in.Isoparametric.Upload(in.Window, flags, 1, VTK_UNSIGNED_CHAR);
  this->UploadedIsoparametricBytes = ok ? in.Isoparametric.Bytes : 0;
  return ok;
}

//------------------------------------------------------------------------------
double vtkHexahedralMeshBuffers::GetIsoparametricBytesPerCell(vtkHexahedralMesh* mesh)
{
  return mesh && mesh->GetNumberOfCells() > 0 ? FlagBytes : 0.0;
}

//------------------------------------------------------------------------------
double vtkHexahedralMeshBuffers::GetGradientBytesPerCell(vtkHexahedralMesh* mesh)
{
  const double cells = mesh ? static_cast<double>(mesh->GetNumberOfCells()) : 0.0;
  return cells == 0.0 ? 0.0 : 3.0 * sizeof(float) * mesh->GetNumberOfPoints() / cells;
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::Bind(vtkShaderProgram* program)
{
  for (auto& sampler : this->Internals->Samplers)
  {
    sampler.second->Texture->Activate();
    program->SetUniformi(sampler.first, sampler.second->Texture->GetTextureUnit());
  }
  // The optional buffers, where uploaded and the program's variant reads them.
  std::pair<const char*, vtkHexahedralTextureBuffer*> optional[2] = {
    { "pointGradients", &this->Internals->PointGradients },
    { "cellIsoparametric", &this->Internals->Isoparametric }
  };
  for (auto& sampler : optional)
  {
    if (sampler.second->Texture->GetHandle() && program->IsUniformUsed(sampler.first))
    {
      sampler.second->Texture->Activate();
      program->SetUniformi(sampler.first, sampler.second->Texture->GetTextureUnit());
    }
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::Unbind()
{
  for (auto& sampler : this->Internals->Samplers)
  {
    sampler.second->Texture->Deactivate();
  }
  for (vtkHexahedralTextureBuffer* optional :
    { &this->Internals->PointGradients, &this->Internals->Isoparametric })
  {
    if (optional->Texture->GetHandle())
    {
      optional->Texture->Deactivate();
    }
  }
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::BindBoundary(vtkOpenGLHelper& pass)
{
  vtkInternals& in = *this->Internals;
  in.Window->GetShaderCache()->ReadyShaderProgram(pass.Program);
  if (pass.AttributeUpdateTime < pass.ShaderSourceTime ||
    pass.AttributeUpdateTime < this->GetMTime())
  {
    pass.VAO->ReleaseGraphicsResources();
    pass.VAO->Bind();
    pass.VAO->AddAttributeArray(
      pass.Program, in.BoundaryPoints, "vertexMC", 0, 3 * sizeof(float), VTK_FLOAT, 3, false);
    pass.AttributeUpdateTime.Modified();
  }
  pass.VAO->Bind();
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::DrawBoundary(vtkOpenGLHelper& pass)
{
  vtkInternals& in = *this->Internals;
  in.BoundaryIndices->Bind();
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * in.TriangleCount), GL_UNSIGNED_INT, nullptr);
  in.BoundaryIndices->Release();
  pass.VAO->Release();
}

//------------------------------------------------------------------------------
vtkIdType vtkHexahedralMeshBuffers::GetNumberOfBoundaryTriangles() const
{
  return this->Internals->TriangleCount;
}

//------------------------------------------------------------------------------
std::string vtkHexahedralMeshBuffers::GetShaderDeclarations()
{
  return std::string(vtkHexahedralCellFrameGLSL) + "#define HRC_INVISIBLE_FLAG " +
    std::to_string(InvisibleFlag) + "u\n" + vtkHexahedralMeshBuffersGLSL;
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Internals->Release(window);
  this->Internals->Window = nullptr;
  this->UploadedBytes = 0;
  this->UploadedGradientBytes = 0;
  this->UploadedIsoparametricBytes = 0;
}

//------------------------------------------------------------------------------
void vtkHexahedralMeshBuffers::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfBoundaryTriangles: " << this->GetNumberOfBoundaryTriangles() << "\n";
  os << indent << "UploadedBytes: " << this->UploadedBytes << "\n";
  os << indent << "UploadedGradientBytes: " << this->UploadedGradientBytes << "\n";
  os << indent << "UploadedIsoparametricBytes: " << this->UploadedIsoparametricBytes << "\n";
}
