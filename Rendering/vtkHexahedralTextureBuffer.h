// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralTextureBuffer.h
 * @brief  A texture buffer and the buffer object behind it.
 *
 * The GPU ray caster's buffers (vtkHexahedralMeshBuffers, the transfer
 * function) are texture buffers read with texelFetch. Real values go 4 per
 * vec4: as floats, or as doubles split into 32-bit words, two doubles per
 * RGBA32UI texel (read by hrcFetch). Internal to the module.
 */

#ifndef vtkHexahedralTextureBuffer_h
#define vtkHexahedralTextureBuffer_h

#include "vtkNew.h"
#include "vtkOpenGLBufferObject.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkTextureObject.h"
#include "vtkType.h"

#include <cstring>
#include <vector>

struct vtkHexahedralTextureBuffer
{
  vtkNew<vtkOpenGLBufferObject> Buffer;
  vtkNew<vtkTextureObject> Texture;
  size_t Bytes = 0; // uploaded

  /// `values` as texels of `components` values of VTK type `vtkType`.
  template <class T>
  bool Upload(vtkOpenGLRenderWindow* window, const std::vector<T>& values, int components, int vtkType)
  {
    this->Release(window);
    std::vector<T> placeholder;
    const std::vector<T>* data = &values;
    if (values.empty())
    {
      placeholder.resize(components); // a buffer texture may not be empty
      data = &placeholder;
    }
    if (!this->Buffer->Upload(*data, vtkOpenGLBufferObject::TextureBuffer))
    {
      return false;
    }
    this->Texture->SetContext(window);
    // Integer texels stay integers (isamplerBuffer, usamplerBuffer); a
    // texture switched between precisions gets its new format.
    const bool integer =
      vtkType == VTK_INT || vtkType == VTK_UNSIGNED_INT || vtkType == VTK_UNSIGNED_CHAR;
    this->Texture->SetInternalFormat(
      this->Texture->GetDefaultInternalFormat(vtkType, components, integer));
    this->Bytes = data->size() * sizeof(T);
    return this->Texture->CreateTextureBuffer(
      static_cast<unsigned int>(data->size() / components), components, vtkType, this->Buffer);
  }

  /// Real values, 4 per vec4 (padded), in single or double precision.
  bool UploadReal(vtkOpenGLRenderWindow* window, std::vector<double> values, bool fp64)
  {
    values.resize((values.size() + 3) / 4 * 4, 0.0);
    if (!fp64)
    {
      return this->Upload(window, std::vector<float>(values.begin(), values.end()), 4, VTK_FLOAT);
    }
    std::vector<unsigned int> words(2 * values.size());
    std::memcpy(words.data(), values.data(), values.size() * sizeof(double));
    return this->Upload(window, words, 4, VTK_UNSIGNED_INT);
  }

  void Release(vtkWindow* window)
  {
    this->Texture->ReleaseGraphicsResources(window);
    this->Buffer->ReleaseGraphicsResources();
    this->Bytes = 0;
  }
};

#endif
