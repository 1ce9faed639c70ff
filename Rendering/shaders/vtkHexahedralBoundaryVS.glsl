//VTK::System::Dec
// SPDX-License-Identifier: BSD-3-Clause
// The mesh's boundary triangles, in the packed mesh's shifted coordinates.
// Both peeling passes draw them with this shader, so their depths agree
// exactly and the second pass can test for equality.

in vec3 vertexMC;
uniform mat4 MCDCMatrix;
invariant gl_Position;

void main()
{
  gl_Position = MCDCMatrix * vec4(vertexMC, 1.0);
}
