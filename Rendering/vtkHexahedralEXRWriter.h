// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralEXRWriter
 * @brief   Writes a float RGBA image as a 32-bit OpenEXR file.
 *
 * vtkHexahedralEXRWriter stores the 4-component "RGBA" point array of a 2D
 * vtkImageData (the float capture of vtkHexahedralRayCastMapper, or the
 * double image of vtkHexahedralReferenceMapper::RenderImage) as the R, G, B
 * and A channels of an OpenEXR file in 32-bit floats, uncompressed, with the
 * image's first row at the bottom as in VTK. The colours stay premultiplied,
 * as OpenEXR expects.
 */

#ifndef vtkHexahedralEXRWriter_h
#define vtkHexahedralEXRWriter_h

#include "vtkObject.h"
#include "vtkRenderingHexRayCastModule.h" // For export macro

class vtkImageData;

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralEXRWriter : public vtkObject
{
public:
  static vtkHexahedralEXRWriter* New();
  vtkTypeMacro(vtkHexahedralEXRWriter, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// The file to write.
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  /// Write `image`; returns false (with an error) if it cannot.
  bool Write(vtkImageData* image);

protected:
  vtkHexahedralEXRWriter() = default;
  ~vtkHexahedralEXRWriter() override;

  char* FileName = nullptr;

private:
  vtkHexahedralEXRWriter(const vtkHexahedralEXRWriter&) = delete;
  void operator=(const vtkHexahedralEXRWriter&) = delete;
};

#endif
