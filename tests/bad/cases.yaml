# The bad-input corpus: each case, what is wrong, and what the one-line error must say.
# file: the scene (relative to tests/bad); line: the line the error must name (null:
# no line); expect: a piece of the message; args: extra options; setup: prepared by
# tests/test_bad_input.py (output_* cases must name the output path, not the scene).
# Every *.yaml here other than this file is a case.
- file: yaml_bad_indent.yaml
  expect: invalid YAML
  line: 4
  why: a mapping key indented one space too far
- file: yaml_unclosed_bracket.yaml
  expect: invalid YAML
  line: 2
  why: a flow sequence closed by the wrong bracket
- file: yaml_tab_indent.yaml
  expect: invalid YAML
  line: 3
  why: a tab used for indentation
- file: yaml_duplicate_key.yaml
  expect: duplicate key 'camera'
  line: 5
  why: the same key twice (YAML would silently keep the last)
- file: yaml_python_tag.yaml
  expect: invalid YAML
  line: 2
  why: a Python object tag (the safe loader refuses it)
- file: yaml_deep_nesting.yaml
  expect: nested too deeply
  line: null
  why: 3000 nested lists (recursion)
- file: yaml_unterminated_string.yaml
  expect: invalid YAML
  line: 4
  why: a quoted string never closed
- file: yaml_alias_undefined.yaml
  expect: invalid YAML
  line: 3
  why: an alias to an anchor never defined
- file: empty.yaml
  expect: the scene is empty
  line: null
  why: nothing but this comment
- file: top_level_list.yaml
  expect: a scene must be a mapping
  line: 2
  why: the document is a list, not a mapping of sections
- file: top_level_string.yaml
  expect: a scene must be a mapping
  line: null
  why: the document is a plain string
- file: unknown_top_key.yaml
  expect: did you mean 'objects'
  line: 2
  why: a misspelt section
- file: no_objects.yaml
  expect: the scene has no objects
  line: null
  why: no objects section
- file: objects_empty.yaml
  expect: the scene has no objects
  line: 2
  why: an empty objects list
- file: objects_not_list.yaml
  expect: objects must be a list
  line: 2
  why: objects is a mapping
- file: object_mesh_and_primitive.yaml
  expect: exactly one of
  line: 3
  why: both mesh and primitive
- file: object_neither.yaml
  expect: exactly one of
  line: 3
  why: neither mesh nor primitive
- file: object_not_mapping.yaml
  expect: must be a mapping
  line: 3
  why: an object given as a bare string
- file: width_string.yaml
  expect: image.width must be a number
  line: 2
  why: a number written as a string
- file: width_zero.yaml
  expect: image.width must be >= 1
  line: 2
  why: a zero image width
- file: width_fraction.yaml
  expect: whole number
  line: 2
  why: a fractional pixel count
- file: fov_boolean.yaml
  expect: camera.fov must be a number
  line: 2
  why: YAML 1.1 reads yes as true
- file: fov_180.yaml
  expect: camera.fov must be <= 179.9
  line: 3
  why: a field of view of 180 degrees
- file: near_negative.yaml
  expect: camera.near must be > 0
  line: 3
  why: a negative near plane
- file: far_before_near.yaml
  expect: must be greater than camera.near
  line: 2
  why: far < near
- file: eye_at_look_at.yaml
  expect: must differ from camera.eye
  line: 2
  why: no view direction
- file: up_parallel.yaml
  expect: must not be parallel
  line: 2
  why: up along the view direction
- file: vector_too_short.yaml
  expect: camera.eye must be a list of 3 numbers
  line: 3
  why: a 2-vector for a point
- file: vector_nan.yaml
  expect: must be finite
  line: 3
  why: NaN in the eye position
- file: number_inf.yaml
  expect: must be finite
  line: 3
  why: an infinite far plane
- file: number_overflow.yaml
  expect: must be finite
  line: 3
  why: 1e400 overflows to infinity
- file: color_negative.yaml
  expect: must be >= 0
  line: 3
  why: a negative colour component
- file: color_wrong_length.yaml
  expect: image.background
  line: 3
  why: a colour of two components
- file: light_unknown_type.yaml
  expect: is not a light type
  line: 3
  why: an unknown light type
- file: light_no_type.yaml
  expect: needs a type
  line: 3
  why: a light without a type
- file: light_misspelt_key.yaml
  expect: did you mean 'cutoff'
  line: 4
  why: a misspelt spot key
- file: light_zero_attenuation.yaml
  expect: not all zero
  line: 4
  why: f_att = 1/0 everywhere
- file: light_flaps_reversed.yaml
  expect: lo <= hi
  line: 5
  why: a flap range upside down
- file: light_spot_up_parallel.yaml
  expect: parallel to the default up
  line: 3
  why: a spot with flaps straight down, no up to fix its frame
- file: light_spot_up_given_parallel.yaml
  expect: parallel to its up
  line: 5
  why: a spot whose up is its direction
- file: lights_not_list.yaml
  expect: lights must be a list
  line: 2
  why: lights given as a mapping
- file: light_zero_direction.yaml
  expect: must not be the zero vector
  line: 3
  why: a directional light with no direction
- file: material_undefined.yaml
  expect: did you mean 'steel'
  line: 6
  why: a material name with a typo
- file: material_bad_key.yaml
  expect: did you mean 'shininess'
  line: 4
  why: a misspelt material key
- file: material_negative.yaml
  expect: must be >= 0
  line: 4
  why: a negative reflectance
- file: transform_zero_scale.yaml
  expect: must not be zero
  line: 4
  why: a zero scale flattens the mesh
- file: transform_unknown_key.yaml
  expect: did you mean 'rotate'
  line: 4
  why: a misspelt transform key
- file: flip_winding_string.yaml
  expect: must be true or false
  line: 4
  why: a quoted boolean
- file: primitive_unknown.yaml
  expect: did you mean 'icosphere'
  line: 3
  why: a misspelt primitive
- file: primitive_subdivisions_20.yaml
  expect: must be <= 7
  line: 4
  why: '20 subdivisions: 10^13 faces'
- file: primitive_param_string.yaml
  expect: must be a number
  line: 4
  why: a word for a count
- file: primitive_huge_mesh.yaml
  expect: faces
  line: 3
  why: a 33-million-face torus
- file: image_too_large.yaml
  expect: over the limit
  line: 2
  why: 10^10 pixels, beyond --max-pixels
- file: image_samples_not_a_power.yaml
  expect: image.samples must be one of 1, 4, 16, 64
  line: 3
  why: 3 x 3 samples (the grid scales exactly only for k a power of two)
- file: image_over_max_pixels_option.yaml
  expect: --max-pixels
  line: null
  why: 3072 pixels with --max-pixels 1000
  args:
  - --max-pixels
  - '1000'
- file: mesh_missing.yaml
  expect: file not found
  line: 3
  why: the mesh file does not exist
- file: mesh_not_string.yaml
  expect: must be a file name
  line: 3
  why: a number for a file name
- file: mesh_unsupported_format.yaml
  expect: unsupported format '.stl'
  line: 3
  why: an STL file
- file: mesh_is_folder.yaml
  expect: is a folder
  line: 3
  why: a folder named like a mesh
- file: mesh_empty_file.yaml
  expect: file is empty
  line: 3
  why: a zero-byte OBJ
- file: mesh_garbage_obj.yaml
  expect: not a text OBJ file
  line: 3
  why: binary garbage named .obj
- file: mesh_garbage_ply.yaml
  expect: PLY
  line: 3
  why: PLY magic followed by garbage
- file: mesh_not_ply.yaml
  expect: no 'ply' magic
  line: 3
  why: an ASCII STL renamed .ply
- file: mesh_truncated_obj.yaml
  expect: 'line 7: a face needs at least 3 corners'
  line: 3
  why: an OBJ cut in the middle of a face line
- file: mesh_truncated_vertex_obj.yaml
  expect: 'line 5: a vertex needs 3 coordinates'
  line: 3
  why: an OBJ cut in the middle of a vertex line
- file: mesh_truncated_ply.yaml
  expect: cannot be read as PLY
  line: 3
  why: a binary PLY missing its last face
- file: mesh_points_obj.yaml
  expect: points only
  line: 3
  why: an OBJ of vertices and no faces
- file: mesh_lines_obj.yaml
  expect: points only
  line: 3
  why: an OBJ of line elements only
- file: mesh_points_ply.yaml
  expect: points only
  line: 3
  why: a PLY point cloud
- file: mesh_nothing_obj.yaml
  expect: holds no triangles
  line: 3
  why: an OBJ that loads as an empty scene
- file: mesh_tristrips_ply.yaml
  expect: triangle strips
  line: 3
  why: a PLY of triangle strips (trimesh returns an empty mesh)
- file: mesh_nan_obj.yaml
  expect: NaN or Inf
  line: 3
  why: a NaN coordinate
- file: mesh_inf_ply.yaml
  expect: NaN or Inf
  line: 3
  why: an infinite coordinate
- file: mesh_overflow_obj.yaml
  expect: NaN or Inf
  line: 3
  why: a coordinate that overflows float64
- file: mesh_reach_1e308_obj.yaml
  expect: beyond the 1e+75 that float64 renders
  line: 3
  why: a closed tetrahedron 1e308 across (the inside-out check's volume overflowed, and RuntimeWarnings printed lines before the message)
- file: mesh_quad_1e300_obj.yaml
  expect: beyond the 1e+75 that float64 renders
  line: 3
  why: a quad 1e300 across (the polygon triangulation's products overflowed, and RuntimeWarnings printed lines before the message)
- file: mesh_zero_area_obj.yaml
  expect: all 3 faces have zero area
  line: 3
  why: every face's corners collinear (rendered an empty image with exit 0)
- file: mesh_repeated_corners_ply.yaml
  expect: all 2 faces have zero area
  line: 3
  why: every face repeats a corner (rendered an empty image with exit 0)
- file: mesh_ply_extra_lines.yaml
  expect: "line 15: more lines than the header counts (4 vertex, 1 face)"
  line: 3
  why: an ASCII PLY whose header counts one face of two (the second was dropped unseen)
- file: mesh_index_out_of_range_obj.yaml
  expect: out of range
  line: 3
  why: a face corner beyond the vertex list
- file: mesh_index_zero_obj.yaml
  expect: index 0
  line: 3
  why: OBJ counts from 1 (trimesh would read 0 as the last vertex)
- file: mesh_index_out_of_range_ply.yaml
  expect: out of range
  line: 3
  why: a PLY face corner beyond the vertex list
- file: mesh_ply_1e12_faces.yaml
  expect: claims 1000000000000 face
  line: 3
  why: a PLY header that claims 10^12 faces
- file: mesh_ply_no_end_header.yaml
  expect: no end_header
  line: 3
  why: a PLY cut inside its header
- file: mesh_ply_bad_count.yaml
  expect: bad element count
  line: 3
  why: a PLY element count that is a word
- file: scene_binary.yaml
  expect: not a text file
  line: 2
  why: binary bytes (invalid UTF-8 at byte 128, line 2)
- file: scene_latin1.yaml
  expect: invalid UTF-8
  line: 3
  why: a Latin-1 e-acute
- file: scene_nul.yaml
  expect: NUL
  line: 2
  why: a NUL byte
- file: does_not_exist.yaml
  expect: scene file not found
  line: null
  why: the scene file does not exist
- file: meshes
  expect: is a folder
  line: null
  why: a folder given as the scene
- file: output_missing_folder.yaml
  expect: output folder does not exist
  line: null
  why: -o into a folder that does not exist
  setup: output_missing_folder
- file: output_is_folder.yaml
  expect: output path is a folder
  line: null
  why: -o naming an existing folder
  setup: output_is_folder
- file: output_bad_extension.yaml
  expect: unsupported output format
  line: null
  why: -o out.gif (JPEG, TIFF, HDR... are written; GIF is not)
  setup: output_gif
- file: output_not_writable.yaml
  expect: not writable
  line: null
  why: -o into a read-only folder
  setup: output_read_only
- file: scene_unreadable.yaml
  expect: not readable
  line: null
  why: a scene file without read permission (chmod 000 in the test)
  setup: unreadable_scene
- file: mesh_unreadable.yaml
  expect: not readable
  line: 3
  why: a mesh file without read permission (chmod 000 in the test)
  setup: unreadable_mesh
- file: light_color_over_limit.yaml
  expect: must be <= 1e+06
  line: 3
  why: a light colour of 1e7 (products of colours, reflectances and gains must fit float32)
- file: material_kd_over_limit.yaml
  expect: must be <= 1000000.0
  line: 4
  why: kd = 1e39 (inf in float32; inf * 0 = NaN where unlit)
- file: shininess_over_limit.yaml
  expect: shininess must be <=
  line: 4
  why: a shininess of 1e300
- file: camera_distance_overflow.yaml
  expect: overflows
  line: 2
  why: eye and look_at 2e308 apart (the view vector overflows)
- file: scene_beyond_float32.yaml
  expect: use --precision float64
  line: 3
  why: a cube 1e10 across under --precision float32
  args:
  - --precision
  - float32
- file: fov_below_precision.yaml
  expect: below the 1e-15 degrees that float64 renders
  line: null
  why: a 1e-300 degree field of view
- file: shininess_below_float32.yaml
  expect: that float32 holds
  line: 3
  why: a shininess float32 rounds to 0 (x^0 = 1 lights the whole surface)
  args:
  - --precision
  - float32
- file: scene_below_float32.yaml
  expect: renders without underflow
  line: 3
  why: a cube 1e-14 across under --precision float32
  args:
  - --precision
  - float32
- file: scene_below_float64.yaml
  expect: renders without underflow
  line: 3
  why: a cube 1e-80 across
- file: yaml_alias_bomb.yaml
  expect: aliases expand to more than 100000 YAML nodes
  line: 2
  why: a 470-byte alias bomb (nine levels of nine aliases)
- file: yaml_alias_recursive.yaml
  expect: aliases expand to more than 100000 YAML nodes
  line: 2
  why: a list holding itself through an alias
- file: mesh_path_control_chars.yaml
  expect: meshes/\x1b]0;pwned\x07.obj
  line: 3
  why: control characters from the scene are escaped, never echoed raw
- file: number_400_digits.yaml
  expect: an integer of 400 digits
  line: 4
  why: an integer past float range (was OverflowError)
- file: number_5000_digits.yaml
  expect: an integer of 5000 digits
  line: 2
  why: an integer over Python's 4300-digit limit (was ValueError in the constructor)
- file: crease_angle_over_180.yaml
  expect: crease_angle
  line: 3
  why: a crease angle is an angle between normals, 0 to 180 degrees
- file: opacity_over_one.yaml
  expect: opacity must be <= 1
  line: 4
  why: an opacity of 1.5 (kt = 1 - opacity must lie in [0, 1])
- file: opacity_negative.yaml
  expect: opacity must be >= 0
  line: 3
  why: an opacity of -0.2
- file: opacity_channel_over_one.yaml
  expect: opacity must lie in [0, 1] in every channel
  line: 5
  why: coloured glass with a green opacity of 1.2
- file: opacity_two_numbers.yaml
  expect: opacity must be a list of 3 numbers
  line: 4
  why: coloured glass takes three opacities (r, g, b), not two
- file: primitive_subnormal_radius.yaml
  expect: objects[0].radius must be >= 1e-150
  line: 4
  why: a subnormal radius (1e-320) has lost its digits; the primitive's unit vectors divide by it
- file: yaml_anchor_chain.yaml
  expect: aliases expand to more than
  line: 1
  why: a chain of 1500 anchors, each a list holding the one before (repr would recurse past the limit)
