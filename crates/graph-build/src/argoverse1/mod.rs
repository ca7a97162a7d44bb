//! Readers for the Argoverse 1 file formats: forecasting CSVs and vector map XML.

pub mod csv;
pub mod map_xml;
