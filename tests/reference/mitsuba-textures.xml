<scene version="3.0.0">
    <!-- Mitsuba's texture conventions: a checkerboard on a rectangle and on a sphere, a bitmap read nearest and one bilinear, each through a to_uv map (scale, rotate, translate), bitmaps clamped and mirrored past their edges, and one read raw (linear). tests/mitsuba_xml.rs renders it against tests/reference/mitsuba-textures-mitsuba.exr (Mitsuba 3 llvm_ad_rgb, 4096 spp). -->
    <default name="spp" value="256"/>
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 14, 10" target="0, 0, 1.4" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="64"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.8"/><rotate x="1" angle="-90"/><translate x="-4"/></transform>
        <bsdf type="diffuse"><texture type="checkerboard" name="reflectance">
            <rgb name="color0" value="0.8, 0.2, 0.1"/><rgb name="color1" value="0.1, 0.3, 0.7"/>
            <transform name="to_uv"><scale x="3" y="2"/><translate x="0.25" y="0.1"/></transform>
        </texture></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.8"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="texels-4x4.png"/><string name="filter_type" value="nearest"/>
            <transform name="to_uv"><rotate z="1" angle="30"/><scale x="1.5" y="1.5"/></transform>
        </texture></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.8"/><rotate x="1" angle="-90"/><translate x="4"/></transform>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="texels-4x4.png"/><boolean name="raw" value="true"/>
            <transform name="to_uv"><translate x="0.3" y="-0.2"/></transform>
        </texture></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.4"/><rotate x="1" angle="-90"/><translate x="-3.2" z="3.6"/></transform>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="texels-4x4.png"/><string name="wrap_mode" value="clamp"/>
            <transform name="to_uv"><scale x="2" y="2"/><translate x="-0.5" y="-0.5"/></transform>
        </texture></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.4"/><rotate x="1" angle="-90"/><translate x="3.2" z="3.6"/></transform>
        <bsdf type="diffuse"><texture type="bitmap" name="reflectance">
            <string name="filename" value="texels-4x4.png"/><string name="wrap_mode" value="mirror"/><string name="filter_type" value="nearest"/>
            <transform name="to_uv"><scale x="2.5" y="2.5"/><translate x="0.1" y="0.3"/></transform>
        </texture></bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="1" z="3"/><float name="radius" value="1"/>
        <bsdf type="diffuse"><texture type="checkerboard" name="reflectance">
            <transform name="to_uv"><scale x="8" y="4"/></transform>
        </texture></bsdf>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>
</scene>
