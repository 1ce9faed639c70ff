// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   vtkHexahedralImageComposite.h
 * @brief  The last stage of both paths: the rays' image blended over the scene.
 *
 * Internal to the module (not wrapped, not installed).
 */

#ifndef vtkHexahedralImageComposite_h
#define vtkHexahedralImageComposite_h

class vtkOpenGLQuadHelper;
class vtkOpenGLRenderWindow;
class vtkRenderer;
class vtkTextureObject;

namespace vtkHexahedralImageComposite
{
/**
 * Blend `image` (premultiplied RGBA, one texel per ray) over the renderer's
 * tile with the composite shader (vtkHexahedralCompositeFS): blend ONE,
 * ONE_MINUS_SRC_ALPHA, no depth test or write (the rays stopped at the
 * scene's depth), each pixel its own texel where the image has the tile's
 * size and bilinear between the rays where it has fewer. The GL state it
 * changes is restored. `quad` is made on first use; its owner deletes it
 * with its graphics resources.
 */
void Draw(vtkOpenGLRenderWindow* window, vtkRenderer* renderer, vtkTextureObject* image,
  vtkOpenGLQuadHelper*& quad);
}

#endif
// VTK-HeaderTest-Exclude: vtkHexahedralImageComposite.h
