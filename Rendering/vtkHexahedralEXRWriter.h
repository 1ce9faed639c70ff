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
 * as OpenEXR expects. It is a vtkImageWriter, used as vtkPNGWriter is:
 * SetInputData (or SetInputConnection), SetFileName, Write. The class exists
 * only where the module was built with OpenEXR (HEXRAYCAST_ENABLE_OPENEXR).
 */

#ifndef vtkHexahedralEXRWriter_h
#define vtkHexahedralEXRWriter_h

#include "vtkImageWriter.h"
#include "vtkRenderingHexRayCastModule.h" // For export macro

class VTKRENDERINGHEXRAYCAST_EXPORT vtkHexahedralEXRWriter : public vtkImageWriter
{
public:
  static vtkHexahedralEXRWriter* New();
  vtkTypeMacro(vtkHexahedralEXRWriter, vtkImageWriter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * Write the input's "RGBA" point array (4 components) to FileName. On
   * failure it reports an error and sets the error code, as VTK's writers
   * do: vtkErrorCode::NoFileNameError, UnknownError (no 4-component "RGBA"
   * array) or CannotOpenFileError (OpenEXR could not write the file).
   */
  void Write() override;

protected:
  vtkHexahedralEXRWriter() = default;
  ~vtkHexahedralEXRWriter() override = default;

private:
  vtkHexahedralEXRWriter(const vtkHexahedralEXRWriter&) = delete;
  void operator=(const vtkHexahedralEXRWriter&) = delete;
};

#endif
