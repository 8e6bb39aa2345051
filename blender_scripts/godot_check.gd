# godot_check.gd: what a Godot 4 game sees of an exported canned animation (.glb or .fbx).
#
#   godot --headless --script /project/blender_scripts/godot_check.gd -- IN.glb|IN.fbx OUT.json [FPS [BAKE_FPS [EXPECTED.json]]]
#
# Loads the file at run time the way a game would (GLTFDocument + GLTFState, or FBXDocument + FBXState, Godot 4.3+),
# generate_scene(state, BAKE_FPS) (default FPS; Godot re-samples every imported track at BAKE_FPS, linear between
# its keys, so BAKE_FPS bounds what survives of the file's curves between frames), adds the scene to the tree, finds the AnimationPlayer and the node its transform tracks
# drive (the avatar), and for every animation plays it and seeks to every frame time k / FPS, k = 0 .. length * FPS,
# with update = true: the AnimationPlayer applies the pose to the node as in a running game, and the node's transform
# is read back. "samples" holds the avatar's global transform (the scene root is at the world origin, so this is what
# a game's renderer uses), "local" its local transform, "tracks" the transform tracks evaluated directly
# (Animation.*_track_interpolate) as a cross-check of the player.
# Each sample: [time, px, py, pz, qx, qy, qz, qw, sx, sy, sz] (Godot's Y-up frame, quaternion xyzw).
# With EXPECTED.json ({"animations": {"NAME.variant": {"times": [...], "location": [[x, y, z], ...]}}}, Godot's time
# and frame, written by godot_check.py --oversample from the core's motion.sample), every animation whose name matches
# a key (the same, '.' -> '_', or ending in it) is also seeked to each of those times: "between" holds the avatar's
# global transform there, "between_pos_max" / "between_pos_max_time" the largest distance from the expected location.
# Also written: the rest transform (before any animation) of the avatar and of every node above it, the mesh's
# bounding box, and each animation's name, length and loop mode (as imported: Godot loops a clip whose name begins
# or ends with "loop" or "cycle", any case; the sampling itself runs with looping off, so that the clip's last pose
# is read at its length). Used by godot_check.py; a developer check, not CI.
extends SceneTree


var _ran := false


# The work runs in the first frame: in _initialize the root window is not yet in the tree, so nodes added there
# have no global transform.
func _process(_delta: float) -> bool:
	if _ran:
		return true
	_ran = true
	var code := 1
	var args := OS.get_cmdline_user_args()
	if args.size() < 2:
		printerr("usage: godot --headless --script godot_check.gd -- IN.glb|IN.fbx OUT.json [FPS [BAKE_FPS [EXPECTED.json]]]")
	else:
		var fps := 24.0
		if args.size() > 2:
			fps = float(args[2])
		var bake_fps := fps
		if args.size() > 3:
			bake_fps = float(args[3])
		var expected := {}
		if args.size() > 4:
			var parsed = JSON.parse_string(FileAccess.get_file_as_string(args[4]))
			if parsed is Dictionary and parsed.get("animations") is Dictionary:
				expected = parsed["animations"]
			else:
				printerr("cannot read the expected samples in ", args[4])
				quit(1)
				return false
		code = run(args[0], args[1], fps, bake_fps, expected)
	quit(code)
	return false


func trs(t: Transform3D) -> Array:
	var q := t.basis.get_rotation_quaternion()
	var s := t.basis.get_scale()
	return [t.origin.x, t.origin.y, t.origin.z, q.x, q.y, q.z, q.w, s.x, s.y, s.z]


func node_info(n: Node3D) -> Dictionary:
	return {"name": String(n.name), "class": n.get_class(), "local": trs(n.transform), "global": trs(n.global_transform)}


func write_json(out_path: String, data: Dictionary) -> int:
	var f := FileAccess.open(out_path, FileAccess.WRITE)
	if f == null:
		printerr("cannot write ", out_path, ": ", error_string(FileAccess.get_open_error()))
		return 1
	f.store_string(JSON.stringify(data, " ", false, true))
	f.close()
	return 0


# The expected samples for the Godot animation ``anim_name`` (see EXPECTED.json above), or {}.
func expected_for(expected: Dictionary, anim_name: String) -> Dictionary:
	for key in expected:
		if anim_name == key or anim_name == key.replace(".", "_"):
			return expected[key]
	for key in expected:
		if anim_name.ends_with(key) or anim_name.ends_with(key.replace(".", "_")):
			return expected[key]
	return {}


func run(in_path: String, out_path: String, fps: float, bake_fps: float, expected: Dictionary) -> int:
	var result := {"file": in_path, "fps": fps, "bake_fps": bake_fps, "godot": Engine.get_version_info()["string"],
			"error": ""}
	var ext := in_path.get_extension().to_lower()
	var doc = null
	var state = null
	if ext == "glb" or ext == "gltf":
		doc = GLTFDocument.new()
		state = GLTFState.new()
	elif ext == "fbx":
		if not ClassDB.class_exists("FBXDocument"):
			result["error"] = "FBXDocument is not in this Godot (needs 4.3+ built with the fbx module)"
			write_json(out_path, result)
			return 3
		doc = ClassDB.instantiate("FBXDocument")
		state = ClassDB.instantiate("FBXState")
	else:
		printerr("not a .glb/.gltf/.fbx: ", in_path)
		return 1
	result["importer"] = doc.get_class()
	var err: int = doc.append_from_file(in_path, state)
	if err != OK:
		result["error"] = "append_from_file: " + error_string(err)
		write_json(out_path, result)
		return 1
	var scene: Node = doc.generate_scene(state, bake_fps)
	if scene == null:
		result["error"] = "generate_scene returned null"
		write_json(out_path, result)
		return 1
	root.add_child(scene)

	var players := scene.find_children("*", "AnimationPlayer", true, false)
	if players.is_empty():
		result["error"] = "no AnimationPlayer"
		write_json(out_path, result)
		return 1
	var player: AnimationPlayer = players[0]
	player.callback_mode_process = AnimationMixer.ANIMATION_CALLBACK_MODE_PROCESS_MANUAL
	var base: Node = player.get_node(player.root_node)
	var names := player.get_animation_list()

	# The avatar: the node the first transform track drives.
	var avatar: Node3D = null
	var track_path := ""
	for anim_name in names:
		var anim: Animation = player.get_animation(anim_name)
		for i in anim.get_track_count():
			var ty := anim.track_get_type(i)
			if ty == Animation.TYPE_POSITION_3D or ty == Animation.TYPE_ROTATION_3D or ty == Animation.TYPE_SCALE_3D:
				track_path = String(anim.track_get_path(i))
				avatar = base.get_node_or_null(NodePath(track_path)) as Node3D
				break
		if avatar != null:
			break
	if avatar == null:
		result["error"] = "no transform track drives a Node3D"
		write_json(out_path, result)
		return 1

	# Rest: before any animation is applied.
	var chain := []
	var meshes := []
	var n: Node = avatar
	while n != null and n != root:
		if n is Node3D:
			chain.push_front(node_info(n))
		n = n.get_parent()
	# The mesh: a MeshInstance3D, or (runtime generate_scene without the converting extension) an
	# ImporterMeshInstance3D whose ImporterMesh is not yet an ArrayMesh; both are Node3Ds with the same transform.
	var mesh_nodes: Array = [avatar]
	mesh_nodes.append_array(avatar.find_children("*", "Node3D", true, false))
	for mi in mesh_nodes:
		var mesh = mi.get("mesh")
		if mesh is ImporterMesh:
			mesh = mesh.get_mesh()
		if not (mesh is Mesh):
			continue
		var box: AABB = mesh.get_aabb()
		var gbox: AABB = (mi as Node3D).global_transform * box
		meshes.append({"name": String(mi.name), "class": mi.get_class(), "aabb_local": [box.position.x,
				box.position.y, box.position.z, box.size.x, box.size.y, box.size.z], "aabb_global": [gbox.position.x,
				gbox.position.y, gbox.position.z, gbox.size.x, gbox.size.y, gbox.size.z]})
	result["scene_root"] = String(scene.name)
	result["avatar"] = String(avatar.name)
	result["avatar_path"] = String(scene.get_path_to(avatar))
	result["track_path"] = track_path
	result["rest_chain"] = chain
	result["meshes"] = meshes
	result["player"] = String(scene.get_path_to(player))

	var animations := []
	for anim_name in names:
		var anim: Animation = player.get_animation(anim_name)
		var tracks := {}
		var track_list := []
		for i in anim.get_track_count():
			var ty := anim.track_get_type(i)
			track_list.append({"path": String(anim.track_get_path(i)), "type": ty, "keys": anim.track_get_key_count(i),
					"interpolation": anim.track_get_interpolation_type(i)})
			if String(anim.track_get_path(i)) == track_path:
				tracks[ty] = i
		var first_key := INF
		for i in tracks.values():
			if anim.track_get_key_count(i) > 0:
				first_key = min(first_key, anim.track_get_key_time(i, 0))
		if first_key == INF:
			first_key = -1.0
		var samples := []
		var local := []
		var direct := []
		# Sampled with looping off (the imported mode is reported): a looping clip seeked to its length shows its
		# first pose, which for a clip whose end is not its start (a name Godot loops by) hides the last one.
		var imported_loop := anim.loop_mode
		anim.loop_mode = Animation.LOOP_NONE
		player.play(anim_name)
		var count := int(round(anim.length * fps))
		for k in count + 1:
			var t := k / fps
			player.seek(t, true)
			samples.append([t] + trs(avatar.global_transform))
			local.append([t] + trs(avatar.transform))
			var p := avatar.position
			var q := avatar.quaternion
			var s := avatar.scale
			if tracks.has(Animation.TYPE_POSITION_3D):
				p = anim.position_track_interpolate(tracks[Animation.TYPE_POSITION_3D], t)
			if tracks.has(Animation.TYPE_ROTATION_3D):
				q = anim.rotation_track_interpolate(tracks[Animation.TYPE_ROTATION_3D], t)
			if tracks.has(Animation.TYPE_SCALE_3D):
				s = anim.scale_track_interpolate(tracks[Animation.TYPE_SCALE_3D], t)
			direct.append([t, p.x, p.y, p.z, q.x, q.y, q.z, q.w, s.x, s.y, s.z])
		var entry := {"name": String(anim_name), "length": anim.length, "loop_mode": imported_loop,
				"first_key": first_key, "tracks": track_list, "samples": samples, "local": local, "tracks_direct": direct}
		var want := expected_for(expected, String(anim_name))
		if not want.is_empty():
			var between := []
			var worst := 0.0
			var worst_time := 0.0
			var times: Array = want["times"]
			var locations: Array = want["location"]
			for i in times.size():
				var t: float = times[i]
				player.seek(t, true)
				var g := avatar.global_transform
				between.append([t] + trs(g))
				var e: Array = locations[i]
				var d := Vector3(g.origin.x - e[0], g.origin.y - e[1], g.origin.z - e[2]).length()
				if d > worst:
					worst = d
					worst_time = t
			entry["between"] = between
			entry["between_pos_max"] = worst
			entry["between_pos_max_time"] = worst_time
		player.stop()
		anim.loop_mode = imported_loop
		animations.append(entry)
	result["animations"] = animations
	return write_json(out_path, result)
