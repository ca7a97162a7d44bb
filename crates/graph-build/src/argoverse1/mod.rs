//! Readers for the Argoverse 1 file formats: forecasting CSVs and vector map XML, and the folder
//! of city maps with its file naming.

pub mod csv;
pub mod map_dir;
pub mod map_name;
pub mod map_xml;
