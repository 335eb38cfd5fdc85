<?xml version="1.0"?>
<!-- The Panda's <visual> elements for the viewer (lvictl.view, docs/VIEWER.md): models/panda/panda.urdf
     has none (the model needs none). Taken from example-robot-data 6.0.0's
     robots/panda_description/urdf/panda.urdf: each link's <collision> element (mesh or boxes),
     as a <visual>, with the mesh paths made relative to this file. The collision meshes are the
     small convex ones (130 kB for the arm, against 10 MB of visual .dae meshes). -->
<robot name="panda_visuals">
  <link name="panda_link0"><visual><geometry><mesh filename="link0.stl"/></geometry></visual></link>
  <link name="panda_link1"><visual><geometry><mesh filename="link1.stl"/></geometry></visual></link>
  <link name="panda_link2"><visual><geometry><mesh filename="link2.stl"/></geometry></visual></link>
  <link name="panda_link3"><visual><geometry><mesh filename="link3.stl"/></geometry></visual></link>
  <link name="panda_link4"><visual><geometry><mesh filename="link4.stl"/></geometry></visual></link>
  <link name="panda_link5"><visual><geometry><mesh filename="link5.stl"/></geometry></visual></link>
  <link name="panda_link6"><visual><geometry><mesh filename="link6.stl"/></geometry></visual></link>
  <link name="panda_link7"><visual><geometry><mesh filename="link7.stl"/></geometry></visual></link>
  <link name="panda_hand"><visual><geometry><mesh filename="hand.stl"/></geometry></visual></link>
  <link name="panda_leftfinger">
    <visual><origin rpy="0 0 0" xyz="0 18.5e-3 11e-3"/><geometry><box size="22e-3 15e-3 20e-3"/></geometry></visual>
    <visual><origin rpy="0 0 0" xyz="0 6.8e-3 2.2e-3"/><geometry><box size="22e-3 8.8e-3 3.8e-3"/></geometry></visual>
    <visual><origin rpy="0.5235987755982988 0 0" xyz="0 15.9e-3 28.35e-3"/><geometry><box size="17.5e-3 7e-3 23.5e-3"/></geometry></visual>
    <visual><origin rpy="0 0 0" xyz="0 7.58e-3 45.25e-3"/><geometry><box size="17.5e-3 15.2e-3 18.5e-3"/></geometry></visual>
  </link>
  <link name="panda_rightfinger">
    <visual><origin rpy="0 0 0" xyz="0 -18.5e-3 11e-3"/><geometry><box size="22e-3 15e-3 20e-3"/></geometry></visual>
    <visual><origin rpy="0 0 0" xyz="0 -6.8e-3 2.2e-3"/><geometry><box size="22e-3 8.8e-3 3.8e-3"/></geometry></visual>
    <visual><origin rpy="-0.5235987755982988 0 0" xyz="0 -15.9e-3 28.35e-3"/><geometry><box size="17.5e-3 7e-3 23.5e-3"/></geometry></visual>
    <visual><origin rpy="0 0 0" xyz="0 -7.58e-3 45.25e-3"/><geometry><box size="17.5e-3 15.2e-3 18.5e-3"/></geometry></visual>
  </link>
</robot>
