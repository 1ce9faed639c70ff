//VTK::System::Dec
// SPDX-License-Identifier: BSD-3-Clause
// Keeps only the pixels whose ray stopped at the step bound (exit record
// HRC_TRUNCATED_EXIT, vtkHexahedralRayCastFS.glsl: cell -2),
// so that an occlusion query counts them.
//VTK::Output::Dec
in vec2 texCoord;
uniform sampler2D exits;

void main()
{
  if (texture(exits, texCoord).a != -2.0)
  {
    discard;
  }
  gl_FragData[0] = vec4(0.0);
}
