//! The official file name of an Argoverse 1 city map,
//! `pruned_argoverse_<CITY>_<ID>_vector_map.xml`, written and parsed.

/// The official map file name for a city and map id.
pub fn map_file_name(city: &str, map_id: u32) -> String {
    format!("pruned_argoverse_{city}_{map_id}_vector_map.xml")
}

/// Splits `pruned_argoverse_<CITY>_<ID>_vector_map.xml` into (city, id).
pub fn parse_map_file_name(name: &str) -> Option<(&str, u32)> {
    let rest = name
        .strip_prefix("pruned_argoverse_")?
        .strip_suffix("_vector_map.xml")?;
    let (city, id) = rest.rsplit_once('_')?;
    if city.is_empty() {
        return None;
    }
    Some((city, id.parse().ok()?))
}
