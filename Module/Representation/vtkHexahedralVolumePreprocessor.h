// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkHexahedralVolumePreprocessor
 * @brief   ParaView's volume preprocessor without the tetrahedralisation.
 *
 * vtkVolumeRepresentationPreprocessor extracts the selected blocks of a
 * composite dataset, merges them into one vtkUnstructuredGrid, removes ghost
 * cells and always splits every cell into tetrahedra, which is what VTK's
 * projected-tetrahedra, Z-sweep and Bunyk mappers draw.
 * vtkHexahedralRayCastMapper needs the hexahedra themselves: this subclass
 * does the same extraction, merge and ghost-cell removal and keeps the cells
 * as they are.
 *
 * @sa vtkHexahedralVolumeRepresentation
 */

#ifndef vtkHexahedralVolumePreprocessor_h
#define vtkHexahedralVolumePreprocessor_h

#include "vtkParaViewHexRayCastModule.h" // For export macro
#include "vtkVolumeRepresentationPreprocessor.h"

class VTKPARAVIEWHEXRAYCAST_EXPORT vtkHexahedralVolumePreprocessor
  : public vtkVolumeRepresentationPreprocessor
{
public:
  static vtkHexahedralVolumePreprocessor* New();
  vtkTypeMacro(vtkHexahedralVolumePreprocessor, vtkVolumeRepresentationPreprocessor);
  void PrintSelf(ostream& os, vtkIndent indent) override;

protected:
  vtkHexahedralVolumePreprocessor();
  ~vtkHexahedralVolumePreprocessor() override;

  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

private:
  vtkHexahedralVolumePreprocessor(const vtkHexahedralVolumePreprocessor&) = delete;
  void operator=(const vtkHexahedralVolumePreprocessor&) = delete;
};

#endif
