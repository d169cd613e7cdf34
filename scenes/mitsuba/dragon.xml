<scene version="3.0.0">
    <!-- The 871k Stanford dragon as a binary PLY (benches/mitsuba/dragon_xml.py; the mesh is not committed). -->
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.15, 0.6" target="0, 0.1, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/></film>
    </sensor>
    <bsdf type="diffuse" id="jade"><rgb name="reflectance" value="0.35, 0.7, 0.45"/></bsdf>
    <shape type="ply"><string name="filename" value="../meshes/dragon-871k.ply"/><ref id="jade"/></shape>
    <emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>
</scene>
