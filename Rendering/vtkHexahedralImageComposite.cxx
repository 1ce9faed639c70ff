// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralImageComposite.h"

#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtk_glew.h"

#include "vtkHexahedralCompositeFS.h"

namespace vtkHexahedralImageComposite
{
void Draw(vtkOpenGLRenderWindow* window, vtkRenderer* renderer, vtkTextureObject* image,
  vtkOpenGLQuadHelper*& quad)
{
  int width, height, x0, y0;
  renderer->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglViewport savedViewport(state);
  vtkOpenGLState::ScopedglScissor savedScissorBox(state);
  vtkOpenGLState::ScopedglBlendFuncSeparate savedBlend(state);
  vtkOpenGLState::ScopedglDepthMask savedDepthMask(state);
  vtkOpenGLState::ScopedglColorMask savedColorMask(state);
  vtkOpenGLState::ScopedglEnableDisable savedBlending(state, GL_BLEND);
  vtkOpenGLState::ScopedglEnableDisable savedDepthTest(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable savedScissor(state, GL_SCISSOR_TEST);
  state->vtkglViewport(x0, y0, width, height);
  state->vtkglScissor(x0, y0, width, height);
  state->vtkglEnable(GL_SCISSOR_TEST);
  state->vtkglDisable(GL_DEPTH_TEST);
  state->vtkglDepthMask(GL_FALSE);
  state->vtkglColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  state->vtkglEnable(GL_BLEND);
  state->vtkglBlendFuncSeparate(GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  if (!quad)
  {
    quad = new vtkOpenGLQuadHelper(window, nullptr, vtkHexahedralCompositeFS, "");
  }
  else
  {
    window->GetShaderCache()->ReadyShaderProgram(quad->Program);
  }
  if (!quad->Program)
  {
    return;
  }
  // Stretched (fewer rays than pixels): bilinear between the rays.
  const bool stretched =
    static_cast<int>(image->GetWidth()) < width || static_cast<int>(image->GetHeight()) < height;
  const int filter = stretched ? vtkTextureObject::Linear : vtkTextureObject::Nearest;
  image->SetMinificationFilter(filter);
  image->SetMagnificationFilter(filter);
  image->Activate();
  quad->Program->SetUniformi("accumulation", image->GetTextureUnit());
  quad->Render();
  image->Deactivate();
}
}
