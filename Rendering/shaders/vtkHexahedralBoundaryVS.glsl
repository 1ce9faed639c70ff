//VTK::System::Dec
// SPDX-License-Identifier: BSD-3-Clause
// The mesh's boundary triangles, in the packed mesh's shifted coordinates.
// Each peeling pass's entry pass draws them with this shader; its
// integration pass covers the targets instead (vtkOpenGLQuadHelper).

in vec3 vertexMC;
uniform mat4 MCDCMatrix;
invariant gl_Position;

void main()
{
  gl_Position = MCDCMatrix * vec4(vertexMC, 1.0);
}
