<?xml version="1.0"?>
<!-- Mitsuba 3's mi.cornell_box() (mitsuba 3.9.1) written as XML by benches/mitsuba/cornell_box_xml.py: the same dictionary, plugin by plugin. -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="39.3077"/>
        <string name="fov_axis" value="smaller"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100.0"/>
        <transform name="to_world"><matrix value="-1 0 0 0 0 0.99999994 0 0 0 0 -0.99999994 3.9000001 0 0 0 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/><rfilter type="gaussian"/></film>
    </sensor>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/></bsdf>
    <bsdf type="diffuse" id="green"><rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/></bsdf>
    <shape type="rectangle" id="light">
        <transform name="to_world"><matrix value="0.229999989 0 0 0 0 -8.30516367e-09 -0.189999998 0.99000001 0 0.189999998 -8.30516367e-09 0.00999999978 0 0 0 1"/></transform>
        <ref id="white"/>
        <emitter type="area"><rgb name="radiance" value="18.387, 13.9873, 6.75357"/></emitter>
    </shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><matrix value="0.99999994 0 0 0 0 -4.37113883e-08 1 -1 0 -1 -4.37113883e-08 0 0 0 0 1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world"><matrix value="0.99999994 0 0 0 0 -4.37113883e-08 -1 1 0 1 -4.37113883e-08 0 0 0 0 1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world"><matrix value="1 0 0 0 0 1 0 0 0 0 1 -1 0 0 0 1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="green-wall">
        <transform name="to_world"><matrix value="-4.37113883e-08 0 -1 1 0 0.99999994 0 0 1 0 -4.37113883e-08 0 0 0 0 1"/></transform>
        <ref id="green"/>
    </shape>
    <shape type="rectangle" id="red-wall">
        <transform name="to_world"><matrix value="-4.37113883e-08 0 1 -1 0 0.99999994 0 0 -1 0 -4.37113883e-08 0 0 0 0 1"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="cube" id="small-box">
        <transform name="to_world"><matrix value="0.28689146 0 -0.087711513 0.335000008 0 0.300000012 0 -0.699999988 0.087711513 0 0.28689146 0.379999995 0 0 0 1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="large-box">
        <transform name="to_world"><matrix value="0.284909755 0 0.0939491391 -0.330000013 0 0.610000014 0 -0.400000006 -0.0939491391 0 0.284909755 -0.280000001 0 0 0 1"/></transform>
        <ref id="white"/>
    </shape>
</scene>
