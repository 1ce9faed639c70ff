//VTK::System::Dec
// SPDX-License-Identifier: BSD-3-Clause
// The volume's accumulated, premultiplied RGBA, blended over the scene.
//VTK::Output::Dec
in vec2 texCoord;
uniform sampler2D accumulation;

void main()
{
  gl_FragData[0] = texture(accumulation, texCoord);
}
