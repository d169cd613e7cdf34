<scene version="3.0.0">
    <!-- Every plugin class caustica reads that a flat scene would not show wrong: an obj without normals (smooth), roughplastic (Beckmann by default), thindielectric, directional, spot and constant emitters, fov about x and the gaussian filter by default. tests/mitsuba_xml.rs renders it against tests/reference/mitsuba-plugins-mitsuba.exr (Mitsuba 3 llvm_ad_rgb, 16384 spp). -->
    <default name="spp" value="256"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 25, 70" target="0, 2, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="80"/><integer name="height" value="60"/></film>
    </sensor>
    <bsdf type="roughplastic" id="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.7"/><float name="alpha" value="0.15"/></bsdf>
    <bsdf type="diffuse" id="floor"><rgb name="reflectance" value="0.5, 0.45, 0.4"/></bsdf>
    <bsdf type="thindielectric" id="pane"/>
    <shape type="obj">
        <string name="filename" value="../../scenes/meshes/bunny.obj"/>
        <transform name="to_world"><scale value="2.5"/><translate y="-10"/></transform>
        <ref id="plastic"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="60"/><rotate x="1" angle="-90"/><translate y="-10"/></transform>
        <ref id="floor"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="12"/><rotate y="1" angle="30"/><translate x="-22" y="2" z="8"/></transform>
        <ref id="pane"/>
    </shape>
    <emitter type="directional"><vector name="direction" value="-1, -2, -0.6"/><rgb name="irradiance" value="3, 2.8, 2.5"/></emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="20, 30, 20" target="0, -5, 0"/></transform>
        <rgb name="intensity" value="2000, 1500, 1000"/>
        <float name="cutoff_angle" value="25"/>
    </emitter>
    <emitter type="constant"><rgb name="radiance" value="0.15, 0.18, 0.22"/></emitter>
</scene>
