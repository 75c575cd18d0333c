<?xml version="1.0"?>
<package format="2">
  <name>vls_humanoid</name>
  <version>0.1.0</version>
  <description>
    The 18-DOF humanoid of Kobayashi, Minami, Yanou, Maeba (Table 1), for
    Drake. humanoid.urdf is generated from parameters.yaml by generate.py.
  </description>
  <maintainer email="noreply@example.com">vls-drm</maintainer>
  <license>BSD-3-Clause</license>
</package>
