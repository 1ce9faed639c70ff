<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <RepresentationProxy name="HexahedralVolumeRepresentation"
                         class="vtkHexahedralVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UnstructuredGridVolumeRepresentation">
      <Documentation
        short_help="Exact volume rendering of hexahedral meshes.">
        The unstructured-grid volume representation drawn by
        vtkHexahedralRayCastMapper: every hexahedron keeps its trilinear
        field, and the emission-absorption integral along each ray is computed
        from that field's cubic, cell after cell, on the CPU or the GPU. A cell array
        colours each cell with its own value, constant inside it. Wedges,
        pyramids and tetrahedra among the hexahedra are drawn in the same
        walk; other cell types (polyhedra, 2D cells) are not drawn.
      </Documentation>

      <!-- Redefined: the superclass lists its own mappers, which need
           tetrahedra; this representation keeps the hexahedra and has one
           mapper. -->
      <StringVectorProperty name="SelectMapper"
                            command="SetActiveVolumeMapper"
                            default_values="Hexahedral ray cast"
                            number_of_elements="1"
                            panel_visibility="never"
                            override="1">
        <StringListDomain name="list">
          <String value="Hexahedral ray cast" />
        </StringListDomain>
        <Documentation>The volume mapper: always the hexahedral ray caster.</Documentation>
      </StringVectorProperty>

      <IntVectorProperty name="HexahedralRenderMode"
                         label="Render Mode"
                         command="SetRequestedRenderMode"
                         default_values="0"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Default" />
          <Entry value="1" text="CPU" />
          <Entry value="2" text="GPU" />
        </EnumerationDomain>
        <Documentation>
          Which ray caster draws the volume: the C++ one (CPU, in parallel
          over the image) or the OpenGL one (GPU). Default takes the CPU
          where OpenGL is a software rasterizer (llvmpipe, OSMesa) or lacks
          what the GPU path needs, and the GPU otherwise. Both compute the
          same exact integral.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="HexahedralAutoAdjustSampleDistances"
                         label="Interactive Level Of Detail"
                         command="SetAutoAdjustSampleDistances"
                         default_values="1"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>
          While the view is being interacted with, cast fewer rays (one
          every few pixels) to keep up with the view's desired frame rate;
          still renders are always drawn at full resolution.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="NumberOfGaussPoints"
                         label="Gauss Points"
                         command="SetNumberOfGaussPoints"
                         default_values="3"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="1" max="8" />
        <Documentation>
          Gauss-Legendre points per span of a ray between two
          transfer-function crossings (1 to 8). The optical depth is exact
          whatever this value, and so is the colour where the colour map is
          constant; the rule integrates the part of the emission that comes
          from the colour changing along the span. More points: closer to the
          exact integral where the colour map varies fast within a cell,
          slower.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="UseDoublePrecision"
                         label="Double Precision"
                         command="SetUseDoublePrecision"
                         default_values="0"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>
          Keep the mesh and, on the GPU path, compute the ray integral in
          double precision (GL_ARB_gpu_shader_fp64). Off: the mesh in single
          precision, in about 60 % of the memory; the GPU path is faster and
          its errors larger on thin cells and steep transfer functions, and
          the CPU path still computes in double.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="MaximumNumberOfPasses"
                         label="Maximum Passes"
                         command="SetMaximumNumberOfPasses"
                         default_values="32"
                         number_of_elements="1"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="1024" />
        <Documentation>
          Bound on the depth-peeling passes of one frame. A ray leaving a
          non-convex mesh (or a rank's piece of a distributed one) re-enters
          it in the next pass; rays still re-entering after this many passes
          are cut short.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="EarlyTerminationOpacity"
                            command="SetEarlyTerminationOpacity"
                            default_values="0.99999"
                            number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>
          A ray stops once its opacity reaches this value (1: never stops
          early).
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="MaximumStepsPerRay"
                         command="SetMaximumStepsPerRay"
                         default_values="10000"
                         number_of_elements="1"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" />
        <Documentation>
          Bound on the cells one ray crosses in one pass; rays that reach it
          stop there and are counted in a warning.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="HexahedralBlendMode"
                         label="Blend Mode"
                         command="SetBlendMode"
                         default_values="0"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Composite" />
          <Entry value="1" text="Maximum Intensity" />
          <Entry value="2" text="Minimum Intensity" />
          <Entry value="5" text="Isosurfaces" />
          <Entry value="32" text="Composite and Isosurfaces" />
        </EnumerationDomain>
        <Documentation>
          What the rays show: the volume (Composite), the largest or smallest
          value of the field along each ray (exact; coloured by the colour map
          and, as opacity, the opacity function at that value), the
          iso-surfaces of the Isosurfaces values alone, or the surfaces inside
          the volume at their exact depth. A surface takes the colour map's
          colour at its value and, as its opacity, the opacity function's
          value there.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="HexahedralIsosurfaceValues"
                            label="Isosurfaces"
                            command="SetIsoSurfaceValue"
                            set_number_command="SetNumberOfIsoSurfaces"
                            number_of_elements="0"
                            number_of_elements_per_command="1"
                            repeat_command="1"
                            use_index="1">
        <Documentation>
          The iso-surface values (any number), found in every cell from the
          exact roots of its trilinear field along each ray.
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="HexahedralSurfaceNormals"
                         label="Surface Normals"
                         command="SetSurfaceNormalMode"
                         default_values="1"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry value="1" text="Smooth" />
          <Entry value="0" text="Exact" />
        </EnumerationDomain>
        <Documentation>
          The normals that light the iso-surfaces: Smooth, the field's
          gradient averaged at the mesh's points and interpolated at each
          hit (continuous across cells, like a contour's interpolated
          normals); Exact, the cell's own gradient at the hit, which shows
          the cells. The surfaces' positions are exact either way.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="HexahedralFieldModel"
                         label="Field Model"
                         command="SetFieldModel"
                         default_values="0"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Fitted" />
          <Entry value="1" text="Isoparametric" />
        </EnumerationDomain>
        <Documentation>
          The field inside each cell: Fitted, the polynomial through its
          vertex values (VTK's own interpolation in parallelepipeds, affine
          wedges and tetrahedra; a cubic along every ray); Isoparametric,
          VTK's interpolation in every cell, as slices and probes show it,
          drawn by the CPU path and slower on twisted cells.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="HexahedralShade"
                         label="Shade"
                         command="SetShade"
                         default_values="0"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>
          Light the iso-surfaces (Blinn-Phong with the view's lights and the
          material below); off: their colour unlit.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="HexahedralAmbient"
                            label="Ambient"
                            command="SetAmbient"
                            default_values="0.1"
                            number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Ambient coefficient of the iso-surfaces' lighting.</Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="HexahedralDiffuse"
                            label="Diffuse"
                            command="SetDiffuse"
                            default_values="0.7"
                            number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Diffuse coefficient of the iso-surfaces' lighting.</Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="HexahedralSpecular"
                            label="Specular"
                            command="SetSpecular"
                            default_values="0.2"
                            number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Specular coefficient of the iso-surfaces' lighting.</Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="HexahedralSpecularPower"
                            label="Specular Power"
                            command="SetSpecularPower"
                            default_values="10"
                            number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="128" />
        <Documentation>Specular exponent of the iso-surfaces' lighting.</Documentation>
      </DoubleVectorProperty>
      <!-- End of HexahedralVolumeRepresentation -->
    </RepresentationProxy>

    <Extension name="UnstructuredGridRepresentation">
      <Documentation>
        Adds "Hexahedral Volume" to the representation types of unstructured
        grids.
      </Documentation>
      <RepresentationType subproxy="HexahedralVolumeRepresentation"
                          text="Hexahedral Volume" />
      <SubProxy>
        <Proxy name="HexahedralVolumeRepresentation"
               proxygroup="representations"
               proxyname="HexahedralVolumeRepresentation" />
        <!-- Colour array, colour map, opacity function, unit distance,
             transform... follow the standard volume representation. -->
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
          <Exception name="SelectMapper" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Hexahedral Volume">
            <Property name="HexahedralRenderMode" />
            <Property name="HexahedralAutoAdjustSampleDistances" />
            <Property name="NumberOfGaussPoints" />
            <Property name="UseDoublePrecision" />
            <Property name="MaximumNumberOfPasses" />
            <Property name="EarlyTerminationOpacity" />
            <Property name="MaximumStepsPerRay" />
            <Property name="HexahedralBlendMode" />
            <Property name="HexahedralIsosurfaceValues" />
            <Property name="HexahedralShade" />
            <Property name="HexahedralSurfaceNormals" />
            <Property name="HexahedralFieldModel" />
            <Property name="HexahedralAmbient" />
            <Property name="HexahedralDiffuse" />
            <Property name="HexahedralSpecular" />
            <Property name="HexahedralSpecularPower" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Hexahedral Volume" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
